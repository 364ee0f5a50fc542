#pragma once
// Atomic file writes: write to a temporary file beside the target, flush, then rename, so a
// reader (or a crash) never sees a half-written file and an old file is never lost.
#include <filesystem>
#include <functional>
#include <string>

namespace metarl {

void write_file_atomic(const std::filesystem::path& path, const std::string& contents);
// For writers that need a path (e.g. torch::save): `write` gets the temporary path.
void write_atomic_with(const std::filesystem::path& path,
                       const std::function<void(const std::filesystem::path& tmp)>& write);
std::string read_file(const std::filesystem::path& path, const std::string& what = "file");

}  // namespace metarl
