// What BLAS libtorch is running on: Debian's LibTorch calls the system libblas.so.3, which
// is either the slow reference BLAS or OpenBLAS depending on update-alternatives.
#include "metarl/core/system.h"

#include <dlfcn.h>
#include <link.h>
#include <malloc.h>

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

}  // namespace metarl
