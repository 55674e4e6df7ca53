#include "centridem/io/folder_lock.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <fstream>
#include <iterator>
#include <thread>

#include "centridem/io/case.hpp"

namespace centridem::io {

namespace {

enum class Outcome { taken, held, unsupported };

// flock without blocking, tried a few times over 0.1 s: folder_lock_holder's brief shared
// lock, or a holder between its unlink and its close, must not turn a real taker away.
Outcome try_flock(int fd, int operation) {
  for (int attempt = 0;; ++attempt) {
    if (::flock(fd, operation | LOCK_NB) == 0) return Outcome::taken;
    if (errno != EWOULDBLOCK) return Outcome::unsupported;
    if (attempt == 4) return Outcome::held;
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
}

std::string first_line(int fd) {
  char text[1024];
  const ssize_t n = ::pread(fd, text, sizeof text, 0);
  if (n <= 0) return "";
  const std::string s(text, static_cast<std::size_t>(n));
  return s.substr(0, s.find('\n'));
}

// "pid P on HOST, since DATE UTC: COMMAND LINE", what the lock file says of its holder.
std::string this_process() {
  char host[256] = "?";
  ::gethostname(host, sizeof host - 1);
  host[sizeof host - 1] = '\0';
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  ::gmtime_r(&now, &utc);
  char when[32];
  std::strftime(when, sizeof when, "%Y-%m-%d %H:%M UTC", &utc);
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string command((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (char& c : command)
    if (c == '\0') c = ' ';
  while (!command.empty() && command.back() == ' ') command.pop_back();
  return fmt::format("pid {} on {}, since {}: {}", ::getpid(), host, when, command);
}

bool same_file(int fd, const std::filesystem::path& path) {
  struct stat by_fd{}, by_path{};
  return ::fstat(fd, &by_fd) == 0 && ::stat(path.c_str(), &by_path) == 0 && by_fd.st_dev == by_path.st_dev &&
         by_fd.st_ino == by_path.st_ino;
}

}  // namespace

FolderLock::FolderLock(const std::filesystem::path& dir, const std::string& name, const std::string& what)
    : path_(dir / name) {
  for (int attempt = 0;; ++attempt) {
    // (A file system whose inodes never match between fstat and stat would keep this loop going.)
    if (attempt == 8) {
      fmt::print(stderr, "warning: cannot lock {}: it keeps changing under the lock; nothing stops a second {} in this folder\n",
                 path_.string(), what);
      return;
    }
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
      fmt::print(stderr, "warning: cannot create {} ({}): nothing stops a second {} in this folder\n", path_.string(),
                 std::strerror(errno), what);
      return;
    }
    const Outcome outcome = try_flock(fd, LOCK_EX);
    if (outcome == Outcome::unsupported) {
      fmt::print(stderr, "warning: cannot lock {} ({}): nothing stops a second {} in this folder\n", path_.string(),
                 std::strerror(errno), what);
      ::close(fd);
      return;
    }
    if (outcome == Outcome::held) {
      const std::string holder = first_line(fd);
      ::close(fd);
      throw CaseError(fmt::format("{}: another {} is running in this folder ({}); wait for it to end, or stop it "
                                  "(SIGTERM: it writes a checkpoint first)",
                                  dir.string(), what, holder.empty() ? "its holder did not say who it is" : holder));
    }
    // A holder that released the lock between this open and this flock has removed the file:
    // the lock taken is then on a file nobody else will find, and the next open makes a new one.
    if (same_file(fd, path_)) {
      fd_ = fd;
      break;
    }
    ::close(fd);
  }
  const std::string text = this_process() + "\n";
  // Only informative: the lock holds whether or not the note is written.
  [[maybe_unused]] const bool noted =
      ::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, text.data(), text.size(), 0) == static_cast<ssize_t>(text.size());
}

FolderLock::~FolderLock() {
  if (fd_ < 0) return;
  // Removed while still held, so that a taker who opened it meanwhile sees it gone (same_file).
  ::unlink(path_.c_str());
  ::close(fd_);
}

bool holds_only_locks(const std::filesystem::path& dir) {
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name != sweep_lock_name && name != run_lock_name) return false;
  }
  return true;
}

std::optional<std::string> folder_lock_holder(const std::filesystem::path& dir, const std::string& name) {
  const int fd = ::open((dir / name).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::optional<std::string> holder;
  if (::flock(fd, LOCK_SH | LOCK_NB) == 0) {
    ::flock(fd, LOCK_UN);
  } else if (errno == EWOULDBLOCK) {
    const std::string line = first_line(fd);
    holder = line.empty() ? "a process that did not say who it is" : line;
  }
  ::close(fd);
  return holder;
}

}  // namespace centridem::io
