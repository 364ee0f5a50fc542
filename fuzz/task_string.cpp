// Task strings ("tiger(accuracy=0.7,horizon=30)") on arbitrary text: a task, or an Error.
// Only the registry's parsing and the tasks' construction run (no solve): a task string with
// a path reads that file, so `pomdp(file=...)` is left out.
#include "envs/common/registry.h"
#include "fuzz_target.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = metarl::fuzz::text_of(data, size);
  if (text.find("pomdp") != std::string::npos || text.find("file") != std::string::npos) return 0;
  return metarl::fuzz::only_clear_errors([&] {
    const auto task = metarl::make_task(text);
    (void)task->spec().input_dim();
  });
}
