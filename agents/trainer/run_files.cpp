// The names of files in a run directory (declared in trainer/evaluation.h). Kept apart from
// the evaluation itself so code without LibTorch (the sweeps, the fuzz targets) links them.
#include <cctype>

#include "trainer/evaluation.h"

namespace metarl {
namespace fs = std::filesystem;

fs::path resolve_checkpoint(const fs::path& run_dir, const std::string& which) {
  if (which == "untrained" || which == "final") return run_dir / "checkpoints" / (which + ".pt");
  return which;
}

std::string file_safe(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' ? c : '_';
  return out;
}

std::string eval_file_name(const std::string& checkpoint, const std::optional<std::string>& task) {
  if (checkpoint == "final" && !task) return "eval.json";
  return "eval_" + file_safe(fs::path(checkpoint).stem().string()) + (task ? "_" + file_safe(*task) : "") + ".json";
}

}  // namespace metarl
