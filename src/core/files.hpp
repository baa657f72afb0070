// File helpers: atomic writes (write to a temporary beside the target, flush,
// rename over it), so a reader never sees a half-written file and an
// interrupted run never destroys what was there before.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace coadm {

// Calls write(stream) on a temporary file next to path, then renames it onto
// path. Throws UserError naming the path if anything fails; the temporary is
// removed on failure and the old file (if any) is left untouched.
// durable: the data are on the disk before the rename (fsync of the file) and
// the rename is before the call returns (fsync of the folder), so a power
// loss leaves the old file or the new one, never an empty or partial one
// (checkpoints and actor files; the other outputs skip the cost).
void write_file_atomic(const std::filesystem::path& path,
                       const std::function<void(std::ostream&)>& write, bool binary = false,
                       bool durable = false);

void write_text_atomic(const std::filesystem::path& path, const std::string& text);

// Removes the temporaries of write_file_atomic in dir (".NAME.tmp.PID") whose
// writer is no longer alive (a process killed in the middle of a write, e.g.
// SIGKILL during a checkpoint); returns how many. A live writer's are kept.
int remove_stale_temporaries(const std::filesystem::path& dir);

// Reads a whole file; throws UserError naming the path if it cannot be read.
std::string read_file(const std::filesystem::path& path);

// Creates a directory (and parents); throws UserError naming it on failure.
void ensure_directory(const std::filesystem::path& dir);

// An exclusive lock on a directory for the life of the object (flock on
// DIR/.lock, which records the holder's pid): a second holder, in this or
// another process, gets a UserError naming the directory, `what` holds it
// and that pid. The kernel releases it when the process ends, killed or not.
class DirectoryLock {
 public:
  DirectoryLock(const std::filesystem::path& dir, const std::string& what);
  ~DirectoryLock();
  DirectoryLock(const DirectoryLock&) = delete;
  DirectoryLock& operator=(const DirectoryLock&) = delete;

 private:
  int fd_ = -1;
};

// The fields of one delimited text line (CSV rows): "a,,b," -> {"a", "", "b", ""}.
std::vector<std::string> split_fields(const std::string& line, char sep = ',');

}  // namespace coadm
