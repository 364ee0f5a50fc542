#pragma once
// Atomic file writes: the contents go to a temporary file beside the target, every write is
// checked (a full disk is an Error naming the file), the file is synced and its size checked,
// and only then renamed over the target. A reader or a crash never sees a half-written file,
// an old file is never lost, and a failed write leaves no temporary behind.
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace metarl {

void write_file_atomic(const std::filesystem::path& path, std::string_view contents);
// The whole of a regular file of at most max_bytes; otherwise an Error naming `what`, the path
// and the reason. Checked before reading: /dev/zero or a FIFO would be read forever, a huge
// file whole.
constexpr uintmax_t kReadFileMaxBytes = 1ull << 30;
std::string read_file(const std::filesystem::path& path, const std::string& what = "file",
                      uintmax_t max_bytes = kReadFileMaxBytes);
// Temporaries a killed writer left beside `dir`'s files (`*.tmp.<pid>`), removed; returns how
// many. Call only while holding the directory's lock (core/run_lock.h).
int remove_stale_temporaries(const std::filesystem::path& dir);

}  // namespace metarl
