#include "core/files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/error.h"

namespace metarl {
namespace fs = std::filesystem;
namespace {

std::string errno_text() { return std::strerror(errno); }

// Writes all of `contents` to a new file at `tmp` and syncs it; throws on any short write.
void write_and_sync(const fs::path& tmp, std::string_view contents, const fs::path& target) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw Error("cannot write " + target.string() + ": " + errno_text());
  size_t done = 0;
  while (done < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + done, contents.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const std::string why = n < 0 ? errno_text() : "no progress";
      ::close(fd);
      throw Error("failed writing " + target.string() + " (" + std::to_string(done) + " of " +
                  std::to_string(contents.size()) + " bytes written): " + why);
    }
    done += static_cast<size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  const std::string sync_error = synced ? "" : errno_text();
  if (::close(fd) != 0 || !synced)
    throw Error("failed writing " + target.string() + ": " + (synced ? errno_text() : sync_error));
  struct stat st {};
  if (::stat(tmp.c_str(), &st) != 0 || static_cast<size_t>(st.st_size) != contents.size())
    throw Error("failed writing " + target.string() + ": the file holds " + std::to_string(st.st_size) + " bytes, " +
                std::to_string(contents.size()) + " were written");
}

}  // namespace

void write_file_atomic(const fs::path& path, std::string_view contents) {
  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  if (ec) throw Error("cannot write " + path.string() + ": cannot create its directory (" + ec.message() + ")");
  fs::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  try {
    write_and_sync(tmp, contents, path);
    fs::rename(tmp, path, ec);
    if (ec) throw Error("cannot write " + path.string() + ": rename failed (" + ec.message() + ")");
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

std::string read_file(const fs::path& path, const std::string& what, uintmax_t max_bytes) {
  std::error_code ec;
  const auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw Error(what + " " + path.string() + ": cannot open (missing or unreadable)");
  if (!fs::is_regular_file(status))
    throw Error(what + " " + path.string() +
                ": not a regular file (a directory, device or FIFO cannot be read as one)");
  const auto size = fs::file_size(path, ec);
  if (ec) throw Error(what + " " + path.string() + ": cannot read its size (" + ec.message() + ")");
  if (size > max_bytes)
    throw Error(what + " " + path.string() + ": " + std::to_string(size) + " bytes, more than the limit of " +
                std::to_string(max_bytes) + " for a " + what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(what + " " + path.string() + ": cannot open (missing or unreadable)");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int remove_stale_temporaries(const fs::path& dir) {
  std::vector<fs::path> stale;
  std::error_code ec;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const size_t at = name.rfind(".tmp.");
    if (at == std::string::npos || !it->is_regular_file()) continue;
    const std::string pid = name.substr(at + 5);
    if (!pid.empty() && pid.find_first_not_of("0123456789") == std::string::npos) stale.push_back(it->path());
  }
  int removed = 0;
  for (const fs::path& p : stale) removed += fs::remove(p, ec) ? 1 : 0;
  return removed;
}

}  // namespace metarl
