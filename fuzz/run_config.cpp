// Config validation: arbitrary JSON text (as a --config file holds) to a resolved config, or
// an Error naming the key path.
#include "agents/trainer/run_config.h"

#include "core/config.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = metarl::fuzz::text_of(data, size);
  if (text.find("pomdp") != std::string::npos || text.find("file") != std::string::npos) return 0;  // reads files
  return metarl::fuzz::only_clear_errors([&] {
    metarl::reject_duplicate_keys(text, "fuzz.json");
    const metarl::json user = metarl::json::parse(text, nullptr, false);
    if (user.is_discarded()) return;  // the syntax: reject_duplicate_keys's parse has reported it
    (void)metarl::RunConfig::from_json(user, "fuzz.json");
  });
}
