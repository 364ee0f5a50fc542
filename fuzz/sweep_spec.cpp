// Sweep specs: arbitrary text as a spec file beside a copy of two configs, expanded to runs
// or refused with an Error naming the key.
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "app/sweep/sweep.h"
#include "fuzz_target.h"

namespace {
std::filesystem::path spec_dir() {
  static const std::filesystem::path dir = [] {
    const auto root = std::filesystem::temp_directory_path() / ("metarl_fuzz_sweep_" + std::to_string(::getpid()));
    std::filesystem::create_directories(root / "experiments");
    std::filesystem::create_directories(root / "tiger_s08");
    std::ofstream(root / "tiger_s08" / "rl2.json") << R"({"task": "tiger_s08", "train": {"updates": 10}})";
    std::ofstream(root / "tiger_s08" / "predictive.json")
        << R"({"task": "tiger_s08", "agent": {"kind": "predictive"}})";
    return root / "experiments";
  }();
  return dir;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = metarl::fuzz::text_of(data, size);
  if (text.find("pomdp") != std::string::npos || text.find("file") != std::string::npos) return 0;  // reads files
  const std::filesystem::path spec = spec_dir() / "spec.json";
  std::ofstream(spec, std::ios::binary | std::ios::trunc) << text;
  return metarl::fuzz::only_clear_errors([&] { (void)metarl::load_sweep_spec(spec); });
}
