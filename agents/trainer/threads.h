#pragma once
#include <string>

namespace metarl {
// Sets LibTorch's intra-op threads once (at::set_num_threads) and logs the BLAS and thread
// count this process runs with.
void configure_threads(int threads);
}  // namespace metarl
