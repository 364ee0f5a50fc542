#pragma once
// An exclusive lock on a directory that one command writes into (a run, a sweep). It is the
// kernel's flock on the directory itself, so it is released when its holder exits in any way
// (a killed run never blocks the next command). A second writer gets an Error naming the
// holder (pid, command, start time). Locks nest within a process: a sweep worker holds its
// run's lock while train, eval and analyse each take it again.
#include <filesystem>
#include <string>

namespace metarl {

class RunLock {
 public:
  // Creates `dir` if missing; `command` says who holds it ("train", "sweep-run 3", ...).
  RunLock(const std::filesystem::path& dir, const std::string& command);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

  // The file beside the lock that names its holder; not part of a run's results.
  static constexpr const char* kHolderFile = ".lock-holder";

 private:
  std::string key_;
};

// Throws unless `dir` is missing or empty (but for the lock's holder file): a new run never
// mixes its files with whatever a directory already holds. `what` names it ("run directory").
void require_empty_dir(const std::filesystem::path& dir, const std::string& what);

}  // namespace metarl
