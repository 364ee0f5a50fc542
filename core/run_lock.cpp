#include "core/run_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <map>
#include <mutex>
#include <vector>

#include "core/error.h"
#include "core/files.h"

namespace metarl {
namespace fs = std::filesystem;
namespace {

struct Held {
  int fd = -1;
  int count = 0;
  fs::path dir;
};

std::mutex g_mutex;
std::map<std::string, Held>& held_locks() {
  static std::map<std::string, Held> locks;
  return locks;
}

std::string now_text() {
  const std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M:%S", std::localtime(&t));
  return buf;
}

std::string holder_of(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir / RunLock::kHolderFile, ec)) return "another process";
  try {
    std::string text = read_file(dir / RunLock::kHolderFile);
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    return text.empty() ? "another process" : text;
  } catch (const Error&) {
    return "another process";
  }
}

}  // namespace

RunLock::RunLock(const fs::path& dir, const std::string& command) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error("cannot create " + dir.string() + ": " + ec.message());
  key_ = fs::weakly_canonical(dir).string();
  std::lock_guard<std::mutex> guard(g_mutex);
  Held& h = held_locks()[key_];
  if (h.count > 0) {
    ++h.count;
    return;
  }
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) {
    held_locks().erase(key_);
    throw Error("cannot open " + dir.string() + " to lock it: " + std::strerror(errno));
  }
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(fd);
    held_locks().erase(key_);
    if (err == EWOULDBLOCK)
      throw Error(dir.string() + " is in use by " + holder_of(dir) +
                  ": one command at a time writes into a directory (wait for it, or stop it first)");
    throw Error("cannot lock " + dir.string() + ": " + std::strerror(err));
  }
  h.fd = fd;
  h.count = 1;
  h.dir = dir;
  try {
    write_file_atomic(dir / kHolderFile,
                      "pid " + std::to_string(::getpid()) + " (metarl " + command + ", since " + now_text() + ")\n");
  } catch (const Error&) {
    // Naming the holder is a courtesy; the lock itself holds without it (e.g. on a full disk).
  }
}

RunLock::~RunLock() {
  std::lock_guard<std::mutex> guard(g_mutex);
  auto it = held_locks().find(key_);
  if (it == held_locks().end() || --it->second.count > 0) return;
  std::error_code ignored;
  fs::remove(it->second.dir / kHolderFile, ignored);
  ::close(it->second.fd);  // releases the flock
  held_locks().erase(it);
}

void require_empty_dir(const fs::path& dir, const std::string& what) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec)) throw Error(what + " " + dir.string() + " exists and is not a directory");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != RunLock::kHolderFile) names.push_back(e.path().filename().string());
  if (names.empty()) return;
  std::sort(names.begin(), names.end());
  std::string listed;
  for (size_t i = 0; i < names.size() && i < 3; ++i) listed += (i ? ", " : "") + names[i];
  if (names.size() > 3) listed += ", ...";
  throw Error(what + " " + dir.string() + " is not empty (" + listed +
              ") and holds no run to continue (no config.json): choose a new or empty directory");
}

}  // namespace metarl
