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

}  // namespace coadm
