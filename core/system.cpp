// What BLAS libtorch is running on: Debian's LibTorch calls the system libblas.so.3, which
// is either the slow reference BLAS or OpenBLAS depending on update-alternatives.
#include "core/system.h"

#include <dlfcn.h>
#include <link.h>
#include <malloc.h>
#include <unistd.h>

#include <csignal>
#include <string>

namespace metarl {
namespace {
int collect(struct dl_phdr_info* info, size_t /*size*/, void* data) {
  auto* out = static_cast<std::string*>(data);
  const std::string name = info->dlpi_name ? info->dlpi_name : "";
  if (name.find("blas") != std::string::npos || name.find("lapack") != std::string::npos) {
    if (!out->empty()) *out += ", ";
    *out += name;
  }
  return 0;
}
}  // namespace

std::string loaded_blas() {
  std::string libs;
  dl_iterate_phdr(collect, &libs);
  // Resolve symlinks like /usr/lib/x86_64-linux-gnu/libblas.so.3 -> openblas-pthread/...
  std::string provider = "unknown";
  if (void* h = dlopen("libblas.so.3", RTLD_NOW | RTLD_NOLOAD)) {
    void* sym = dlsym(h, "openblas_get_config");
    provider = sym ? "OpenBLAS" : "reference or other BLAS (no openblas_get_config)";
    if (sym) {
      using Fn = char* (*)();
      provider += std::string(" (") + reinterpret_cast<Fn>(sym)() + ")";
    }
    dlclose(h);
  }
  return provider + (libs.empty() ? "" : " [" + libs + "]");
}

void keep_freed_memory() {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

namespace {
std::atomic<bool> g_stop{false};
volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_stop_signal(int sig) {
  if (g_stop.load()) ::_exit(128 + sig);
  g_signal = sig;
  g_stop.store(true);
}
}  // namespace

void install_stop_handlers() {
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
}

const std::atomic<bool>& stop_requested() { return g_stop; }

int received_stop_signal() { return static_cast<int>(g_signal); }

}  // namespace metarl
