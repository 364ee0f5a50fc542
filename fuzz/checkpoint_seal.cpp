// Our check of a checkpoint before LibTorch reads it: arbitrary bytes are accepted (sealed,
// or a sound unsealed zip) or refused with a reason; the check reads no byte out of bounds
// (AddressSanitizer) and never throws.
#include "core/sealed_archive.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const metarl::SealCheck check = metarl::check_sealed_archive(metarl::fuzz::text_of(data, size));
  if (!check.ok && check.problem.empty()) std::abort();  // a refusal must say why
  return 0;
}
