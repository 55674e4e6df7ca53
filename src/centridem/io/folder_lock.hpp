#pragma once
// One process at a time in a folder: one sweep per sweep folder, one run per case folder. Two
// at once would write the same checkpoints and results over each other.
//
// The lock is an advisory flock on a file in the folder, which the kernel releases when the
// holding process ends, however it ends (a crash or SIGKILL leaves no stale lock). The file
// says who holds it (pid, host, since when, command line), so that whoever is refused learns
// which process to wait for or stop; it is removed on release. Where flock fails the lock is
// skipped with a warning: nothing stops a second process there. Some network file systems take
// flock without complaint but lock only within one machine (NFS mounted nolock or
// local_lock=flock, Lustre with localflock): processes on other nodes are then not stopped.
#include <filesystem>
#include <optional>
#include <string>

namespace centridem::io {

class FolderLock {
 public:
  // Takes DIR/NAME (the folder must exist). Throws io::CaseError naming the holder when
  // another process, or another FolderLock of this one, holds it; `what` names the activity
  // in that message ("sweep", "run").
  FolderLock(const std::filesystem::path& dir, const std::string& name, const std::string& what);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  std::filesystem::path path_;
  int fd_ = -1;
};

// Who holds DIR/NAME right now ("pid 123 on host, since 2026-12-18 00:24 UTC: centridem run
// ..."), or nullopt when nobody does. Never creates the file.
std::optional<std::string> folder_lock_holder(const std::filesystem::path& dir, const std::string& name);

// The lock files' names.
inline constexpr const char* sweep_lock_name = ".sweep.lock";
inline constexpr const char* run_lock_name = ".run.lock";

// Whether an existing folder holds nothing but lock files: a folder that a lock has just been
// taken in, or that a killed holder left its file in, is as empty as it was.
bool holds_only_locks(const std::filesystem::path& dir);

}  // namespace centridem::io
