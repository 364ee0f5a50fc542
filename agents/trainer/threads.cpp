#include "agents/trainer/threads.h"

#include <dlfcn.h>
#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include "core/system.h"

namespace metarl {

namespace {
// Debian's LibTorch is built against the generic libblas.so.3, so at::set_num_threads does not
// reach OpenBLAS when it provides that library: left alone, OpenBLAS starts a thread per core
// and a `threads: 1` run uses the whole machine. Found at run time because the reference BLAS
// has no such symbol.
void set_openblas_threads(int threads) {
  using SetThreads = void (*)(int);
  if (auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(threads);
}
}  // namespace

void configure_threads(int threads) {
  at::set_num_threads(threads);
  set_openblas_threads(threads);
  keep_freed_memory();
  spdlog::info("BLAS: {} | torch intra-op threads: {} (BLAS threads set to the same)", loaded_blas(),
               at::get_num_threads());
}

}  // namespace metarl
