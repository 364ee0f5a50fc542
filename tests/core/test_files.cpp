// Atomic writes under a failing disk, the run-directory lock, and the checkpoint seal.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>

#include "core/error.h"
#include "core/files.h"
#include "core/resources.h"
#include "core/run_lock.h"
#include "core/sealed_archive.h"

namespace metarl {
namespace fs = std::filesystem;
namespace {

fs::path fresh(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("metarl_files_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// RLIMIT_FSIZE makes a write past the limit fail (EFBIG), as a full disk does (ENOSPC).
struct FileSizeLimit {
  explicit FileSizeLimit(rlim_t bytes) {
    std::signal(SIGXFSZ, SIG_IGN);
    getrlimit(RLIMIT_FSIZE, &old);
    rlimit r = old;
    r.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &r);
  }
  ~FileSizeLimit() { setrlimit(RLIMIT_FSIZE, &old); }
  rlimit old{};
};

bool has_temporaries(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
  return false;
}

// A minimal valid zip (one stored, empty entry "a"), as an unsealed format-1 checkpoint is.
std::string tiny_zip() {
  auto le = [](std::string& s, uint64_t v, int n) {
    for (int i = 0; i < n; ++i) s += static_cast<char>((v >> (8 * i)) & 0xFF);
  };
  std::string z;
  le(z, 0x04034b50, 4), le(z, 20, 2), le(z, 0, 2), le(z, 0, 2), le(z, 0, 4), le(z, 0, 4), le(z, 0, 4), le(z, 0, 4);
  le(z, 1, 2), le(z, 0, 2), z += "a";
  const size_t cd = z.size();
  le(z, 0x02014b50, 4), le(z, 20, 2), le(z, 20, 2), le(z, 0, 2), le(z, 0, 2), le(z, 0, 4), le(z, 0, 4), le(z, 0, 4);
  le(z, 0, 4), le(z, 1, 2), le(z, 0, 2), le(z, 0, 2), le(z, 0, 2), le(z, 0, 2), le(z, 0, 4), le(z, 0, 4), z += "a";
  const size_t cd_size = z.size() - cd;
  le(z, 0x06054b50, 4), le(z, 0, 2), le(z, 0, 2), le(z, 1, 2), le(z, 1, 2), le(z, cd_size, 4), le(z, cd, 4),
      le(z, 0, 2);
  return z;
}

}  // namespace

TEST(Files, AFailedWriteIsAnErrorNamingTheFileAndKeepsTheOldFile) {
  const fs::path dir = fresh("full");
  const fs::path target = dir / "checkpoint.pt";
  write_file_atomic(target, "old contents");
  const std::string big(200000, 'x');
  std::string what;
  {
    const FileSizeLimit limit(65536);
    what = error_of([&] { write_file_atomic(target, big); });
  }
  EXPECT_NE(what.find(target.string()), std::string::npos) << what;
  EXPECT_NE(what.find("of 200000 bytes written"), std::string::npos) << what;
  EXPECT_EQ(read_file(target), "old contents");
  EXPECT_FALSE(has_temporaries(dir));
  fs::remove_all(dir);
}

TEST(Files, StaleTemporariesAreRemovedAndOthersKept) {
  const fs::path dir = fresh("stale");
  fs::create_directories(dir / "checkpoints");
  write_file_atomic(dir / "checkpoints" / "update_100.pt.tmp.12345", "half");
  write_file_atomic(dir / "notes.tmp.txt", "not ours");
  write_file_atomic(dir / "metrics.csv", "kept");
  EXPECT_EQ(remove_stale_temporaries(dir), 1);
  EXPECT_FALSE(fs::exists(dir / "checkpoints" / "update_100.pt.tmp.12345"));
  EXPECT_TRUE(fs::exists(dir / "notes.tmp.txt"));
  EXPECT_TRUE(fs::exists(dir / "metrics.csv"));
  fs::remove_all(dir);
}

TEST(RunLock, NestsWithinAProcessAndRefusesAnotherHolder) {
  const fs::path dir = fresh("lock");
  {
    const RunLock outer(dir, "sweep-run 0");
    const RunLock inner(dir, "train");  // the same process: nested, not refused
    EXPECT_TRUE(fs::exists(dir / RunLock::kHolderFile));
  }
  EXPECT_FALSE(fs::exists(dir / RunLock::kHolderFile));
  // Another holder: a flock on its own open file description, as another process has.
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
  write_file_atomic(dir / RunLock::kHolderFile, "pid 4242 (metarl train, since then)\n");
  const std::string what = error_of([&] { RunLock second(dir, "train --resume"); });
  EXPECT_NE(what.find("is in use by pid 4242 (metarl train"), std::string::npos) << what;
  ::close(fd);  // the holder "dies": the kernel releases its lock
  EXPECT_NO_THROW(RunLock third(dir, "train --resume"));
  fs::remove_all(dir);
}

TEST(RunLock, ANewRunNeedsAnEmptyDirectory) {
  const fs::path dir = fresh("reuse");
  EXPECT_NO_THROW(require_empty_dir(dir, "run directory"));  // missing
  fs::create_directories(dir);
  write_file_atomic(dir / RunLock::kHolderFile, "pid 1\n");
  EXPECT_NO_THROW(require_empty_dir(dir, "run directory"));
  write_file_atomic(dir / "final.pt", "old");
  const std::string what = error_of([&] { require_empty_dir(dir, "run directory"); });
  EXPECT_NE(what.find("not empty (final.pt)"), std::string::npos) << what;
  fs::remove_all(dir);
}

TEST(SealedArchive, Crc32MatchesTheStandardCheckValue) { EXPECT_EQ(crc32("123456789"), 0xCBF43926u); }

TEST(SealedArchive, ASealedArchivePassesAndEveryDamageIsNamed) {
  const std::string zip = tiny_zip();
  const SealCheck legacy = check_sealed_archive(zip);
  EXPECT_TRUE(legacy.ok) << legacy.problem;
  EXPECT_EQ(legacy.format, 1);
  const std::string sealed = seal_archive(zip);
  const SealCheck good = check_sealed_archive(sealed);
  EXPECT_TRUE(good.ok) << good.problem;
  EXPECT_EQ(good.format, kSealedFormat);
  EXPECT_THROW(seal_archive(sealed), Error);  // already carries a comment

  std::string flipped = sealed;
  flipped[10] ^= 1;
  EXPECT_NE(check_sealed_archive(flipped).problem.find("checksum mismatch"), std::string::npos);
  EXPECT_NE(check_sealed_archive(sealed.substr(0, sealed.size() - 30)).problem.find("no zip end record"),
            std::string::npos);
  EXPECT_NE(check_sealed_archive(zip.substr(0, 40)).problem.find("no zip end record"), std::string::npos);
  EXPECT_NE(check_sealed_archive("PK").problem.find("too short"), std::string::npos);
  EXPECT_FALSE(check_sealed_archive(std::string(100, '\0')).ok);
  // An end record pointing its directory past the file.
  std::string bad_offset = zip;
  bad_offset[bad_offset.size() - 6] = static_cast<char>(0x7F);
  EXPECT_NE(check_sealed_archive(bad_offset).problem.find("outside the file"), std::string::npos);
}

}  // namespace metarl

namespace metarl {
namespace {
// Sets an environment variable for one scope.
struct ScopedEnv {
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    ::setenv(name, value, 1);
  }
  ~ScopedEnv() { had_ ? (void)::setenv(name_, old_.c_str(), 1) : (void)::unsetenv(name_); }
  const char* name_;
  std::string old_;
  bool had_ = false;
};
}  // namespace

TEST(Resources, LimitsComeFromTheEnvironmentAndRlimitAs) {
  {
    const ScopedEnv e("METARL_MEMORY_LIMIT", "1.5G");
    EXPECT_DOUBLE_EQ(memory_limit_bytes(), 1.5 * 1024 * 1024 * 1024);
  }
  {
    const ScopedEnv e("METARL_SOLVE_TIME_LIMIT", "2h");
    EXPECT_DOUBLE_EQ(solve_time_limit_seconds(), 7200);
  }
  for (const char* bad : {"lots", "-3G", "12X", "0"}) {
    const ScopedEnv e("METARL_MEMORY_LIMIT", bad);
    const std::string what = error_of([] { memory_limit_bytes(); });
    EXPECT_NE(what.find("METARL_MEMORY_LIMIT='" + std::string(bad) + "'"), std::string::npos) << what;
  }
  rlimit old{};
  getrlimit(RLIMIT_AS, &old);
  rlimit low = old;
  low.rlim_cur = 3ull << 30;
  ASSERT_EQ(setrlimit(RLIMIT_AS, &low), 0);
  const double limit = memory_limit_bytes();
  setrlimit(RLIMIT_AS, &old);
  EXPECT_LE(limit, 3.0 * (1ull << 30));
}

TEST(Resources, AnEstimatePastALimitIsRefusedWithTheEstimateAndTheRemedy) {
  const ScopedEnv m("METARL_MEMORY_LIMIT", "1G");
  const ScopedEnv t("METARL_SOLVE_TIME_LIMIT", "60");
  EXPECT_NO_THROW(check_resources({1e8, 30, ""}, "a small solve"));
  const std::string memory = error_of([] { check_resources({3e9, 0, "a table"}, "the big solve"); });
  EXPECT_NE(memory.find("the big solve needs about 2.8 GiB of memory (a table), more than the limit of 1.0 GiB"),
            std::string::npos)
      << memory;
  EXPECT_NE(memory.find("METARL_MEMORY_LIMIT"), std::string::npos) << memory;
  const std::string time = error_of([] { check_resources({1e6, 7200, ""}, "the long solve"); });
  EXPECT_NE(time.find("the long solve would take about 2.0 h, more than the limit of 60 s"), std::string::npos) << time;
  EXPECT_NE(time.find("METARL_SOLVE_TIME_LIMIT"), std::string::npos) << time;
}
}  // namespace metarl
