#include "core/files.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <stdexcept>

#include "core/error.hpp"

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

}  // namespace coadm
