// The names of files in a run directory (declared in trainer/evaluation.h). Kept apart from
// the evaluation itself so code without LibTorch (the sweeps, the fuzz targets) links them.
#include <algorithm>
#include <cctype>
#include <vector>

#include "agents/trainer/evaluation.h"
#include "core/error.h"

namespace metarl {
namespace fs = std::filesystem;

namespace {
// update_<N>: a periodic checkpoint, by the update it was written at.
bool is_update_name(const std::string& s) {
  return s.size() > 7 && s.rfind("update_", 0) == 0 &&
         std::all_of(s.begin() + 7, s.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
}
}  // namespace

fs::path resolve_checkpoint(const fs::path& run_dir, const std::string& which) {
  if (which != "untrained" && which != "final" && !is_update_name(which)) return which;
  const fs::path path = run_dir / "checkpoints" / (which + ".pt");
  if (fs::exists(path)) return path;
  std::vector<std::string> names;
  if (fs::is_directory(run_dir / "checkpoints"))
    for (const auto& entry : fs::directory_iterator(run_dir / "checkpoints"))
      if (entry.path().extension() == ".pt") names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  std::string have;
  for (const std::string& n : names) have += (have.empty() ? "" : ", ") + n;
  throw Error("run " + run_dir.string() + " has no checkpoint '" + which + "' (" +
              (have.empty() ? std::string("it has none") : "it has: " + have) + ")");
}

std::string file_safe(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' ? c : '_';
  return out;
}

std::string eval_file_name(const std::string& checkpoint, const std::optional<std::string>& task,
                           std::optional<int64_t> other_episodes) {
  if (checkpoint == "final" && !task && !other_episodes) return "eval.json";
  return "eval_" + file_safe(fs::path(checkpoint).stem().string()) + (task ? "_" + file_safe(*task) : "") +
         (other_episodes ? "_e" + std::to_string(*other_episodes) : "") + ".json";
}

}  // namespace metarl
