// The .POMDP reader on arbitrary text: a model, or an Error naming the line.
#include "envs/pomdp/pomdp_file.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  return metarl::fuzz::only_clear_errors([&] {
    const metarl::PomdpModel m = metarl::parse_pomdp(metarl::fuzz::text_of(data, size), "fuzz.POMDP");
    (void)m.expected_reward();
  });
}
