#include "trainer/threads.h"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include "metarl/core/system.h"

namespace metarl {

void configure_threads(int threads) {
  at::set_num_threads(threads);
  spdlog::info("BLAS: {} | torch intra-op threads: {}", loaded_blas(), at::get_num_threads());
}

}  // namespace metarl
