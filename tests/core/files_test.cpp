#include "core/files.hpp"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <random>
#include <thread>

#include <filesystem>
#include <stdexcept>

#include "core/error.hpp"
#include "core/hash.hpp"

namespace coadm {

namespace fs = std::filesystem;

TEST(Files, AtomicWriteReplacesAndFailureKeepsOld) {
  const fs::path dir = fs::temp_directory_path() / "coadm_files_test";
  fs::remove_all(dir);
  ensure_directory(dir);
  const fs::path f = dir / "a.txt";
  write_text_atomic(f, "first");
  EXPECT_EQ(read_file(f), "first");
  // A writer that fails half-way leaves the old content and no temporary.
  EXPECT_THROW(write_file_atomic(f,
                                 [](std::ostream& os) {
                                   os << "partial";
                                   throw std::runtime_error("interrupted");
                                 }),
               std::runtime_error);
  EXPECT_EQ(read_file(f), "first");
  int entries = 0;
  for (auto& e : fs::directory_iterator(dir)) entries += e.is_regular_file();
  EXPECT_EQ(entries, 1);
  write_text_atomic(f, "second");
  EXPECT_EQ(read_file(f), "second");
  EXPECT_THROW(read_file(dir / "missing.txt"), UserError);
  fs::remove_all(dir);
}

TEST(Files, ADirectoryLockHasOneHolderAtATime) {
  const fs::path dir = fs::temp_directory_path() / "coadm_files_lock_test";
  fs::remove_all(dir);
  ensure_directory(dir);
  {
    const DirectoryLock first(dir, "training run");
    try {
      const DirectoryLock second(dir, "training run");
      FAIL() << "two holders";
    } catch (const UserError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(dir.string() + " is in use by another training run (pid " + std::to_string(::getpid()) + ")"),
                std::string::npos)
          << m;
    }
  }
  // Released with its holder.
  EXPECT_NO_THROW(DirectoryLock again(dir, "training run"));
  fs::remove_all(dir);
}

TEST(Files, TemporariesOfDeadWritersAreRemovedOnlyThose) {
  const fs::path dir = fs::temp_directory_path() / "coadm_files_stale_test";
  fs::remove_all(dir);
  ensure_directory(dir);
  const fs::path dead = dir / ".checkpoint.bin.tmp.2147483646";  // no such process
  const fs::path live = dir / (".actor.pt.tmp." + std::to_string(::getpid()));  // this process: alive
  for (const fs::path& p : {dead, live, dir / "checkpoint.bin", dir / ".tmp.12", dir / ".x.tmp.abc"}) {
    write_text_atomic(p, "x");
  }
  EXPECT_EQ(remove_stale_temporaries(dir), 1);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(dir / "checkpoint.bin"));
  EXPECT_TRUE(fs::exists(dir / ".tmp.12"));
  EXPECT_TRUE(fs::exists(dir / ".x.tmp.abc"));
  fs::remove_all(dir);
}

// A writer killed (SIGKILL) at random points in a durable write loop never
// leaves a file that reads wrong: the file is always one whole generation,
// and the dead writer's temporary is the only debris, removed at the next start.
TEST(Files, AWriterKilledAtRandomNeverLeavesAFileThatReadsWrong) {
  const fs::path dir = fs::temp_directory_path() / ("coadm_files_kill_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ensure_directory(dir);
  const fs::path file = dir / "checkpoint.bin";
  // Generation g: a header line "g N CHECKSUM" then N bytes.
  auto content = [](uint64_t g) {
    std::string body(1 << 20, static_cast<char>('a' + g % 26));
    body[g % body.size()] = '#';
    return std::to_string(g) + " " + std::to_string(body.size()) + " " + std::to_string(fnv1a(body)) + "\n" + body;
  };
  auto reads_right = [](const std::string& text) {
    const size_t nl = text.find('\n');
    if (nl == std::string::npos) return false;
    uint64_t g = 0, n = 0, sum = 0;
    if (std::sscanf(text.substr(0, nl).c_str(), "%lu %lu %lu", &g, &n, &sum) != 3) return false;
    return text.size() == nl + 1 + n && fnv1a(text.substr(nl + 1)) == sum;
  };
  write_file_atomic(file, [&](std::ostream& os) { os << content(0); }, true, true);
  std::mt19937 rng(12345);
  uint64_t newest = 0;
  for (int cycle = 0; cycle < 25; ++cycle) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      for (uint64_t g = 1;; ++g) write_file_atomic(file, [&](std::ostream& os) { os << content(g); }, true, true);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(std::uniform_int_distribution<int>(0, 30000)(rng)));
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
    const std::string text = read_file(file);
    ASSERT_TRUE(reads_right(text)) << "cycle " << cycle << ": a torn file of " << text.size() << " bytes";
    newest = std::max<uint64_t>(newest, std::stoull(text.substr(0, text.find(' '))));
    EXPECT_LE(remove_stale_temporaries(dir), 1);  // at most the killed writer's one temporary
    size_t left = 0;
    for (const auto& e : fs::directory_iterator(dir)) left += e.path() != file;
    EXPECT_EQ(left, 0u) << "debris after cycle " << cycle;
  }
  EXPECT_GT(newest, 0u);  // the writers got through whole writes too
  fs::remove_all(dir);
}

}  // namespace coadm
