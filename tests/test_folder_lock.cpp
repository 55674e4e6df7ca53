// One process at a time in a folder (io::FolderLock): a second taker is refused and told who
// holds the lock, nothing of the holder's is touched, and the lock ends with its holder, even
// one killed without warning.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "centridem/io/case.hpp"
#include "centridem/io/folder_lock.hpp"
#include "helpers.hpp"

namespace fs = std::filesystem;
using namespace centridem;

namespace {

fs::path fresh_folder(const std::string& name) {
  const fs::path dir = centridem::testing::test_path(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string text_of(const fs::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

const std::string this_pid = "pid " + std::to_string(::getpid()) + " on ";

}  // namespace

TEST(FolderLock, ASecondTakerIsRefusedAndToldWhoHoldsIt) {
  const fs::path dir = fresh_folder("folder_lock_second");
  EXPECT_FALSE(io::folder_lock_holder(dir, io::run_lock_name));
  {
    const io::FolderLock first(dir, io::run_lock_name, "run");
    const auto holder = io::folder_lock_holder(dir, io::run_lock_name);
    ASSERT_TRUE(holder);
    EXPECT_NE(holder->find(this_pid), std::string::npos) << *holder;
    EXPECT_NE(holder->find("UTC: "), std::string::npos) << *holder;  // since when, and the command line
    try {
      const io::FolderLock second(dir, io::run_lock_name, "run");
      ADD_FAILURE() << "a second lock on the same folder was taken";
    } catch (const io::CaseError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find("another run is running in this folder"), std::string::npos) << message;
      EXPECT_NE(message.find(this_pid), std::string::npos) << message;
    }
    const io::FolderLock other_name(dir, io::sweep_lock_name, "sweep");  // another lock altogether
  }
  EXPECT_FALSE(io::folder_lock_holder(dir, io::run_lock_name));
  EXPECT_FALSE(fs::exists(dir / io::run_lock_name)) << "a released lock leaves no file";
  EXPECT_NO_THROW(io::FolderLock(dir, io::run_lock_name, "run"));
}

TEST(FolderLock, EndsWithItsHolderEvenOneKilledWithoutWarning) {
  const fs::path dir = fresh_folder("folder_lock_killed");
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      const io::FolderLock lock(dir, io::run_lock_name, "run");
      const char byte = 1;
      if (::write(ready[1], &byte, 1) == 1) ::pause();
    } catch (...) {
    }
    ::_exit(1);
  }
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1);
  const auto holder = io::folder_lock_holder(dir, io::run_lock_name);
  ASSERT_TRUE(holder);
  EXPECT_NE(holder->find("pid " + std::to_string(child) + " on "), std::string::npos) << *holder;
  EXPECT_THROW(io::FolderLock(dir, io::run_lock_name, "run"), io::CaseError);
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  EXPECT_TRUE(fs::exists(dir / io::run_lock_name)) << "a killed holder cannot remove its file";
  EXPECT_FALSE(io::folder_lock_holder(dir, io::run_lock_name)) << "but the kernel has released its lock";
  EXPECT_NO_THROW(io::FolderLock(dir, io::run_lock_name, "run"));
  ::close(ready[0]);
  ::close(ready[1]);
}

// `centridem run` into a folder another run holds is refused with status 2 before it writes
// anything, whether it would resume there or start again (--force).
TEST(FolderLock, ARunIsRefusedInAFolderAnotherRunHolds) {
  const fs::path dir = fresh_folder("folder_lock_run");
  const fs::path quick = fs::path(CENTRIDEM_SOURCE_DIR) / "examples" / "quick.toml";
  fs::copy_file(quick, dir / "case.toml");
  { std::ofstream(dir / "checkpoint.bin") << "the other run's checkpoint"; }
  const io::FolderLock other_run(dir, io::run_lock_name, "run");
  const fs::path err = centridem::testing::test_path("folder_lock_run_err.txt");
  const std::string exe = CENTRIDEM_EXE;
  for (const std::string& args : {" run --resume " + dir.string(), " run " + quick.string() + " --out " + dir.string() + " --force"}) {
    const int status = std::system((exe + args + " > /dev/null 2> " + err.string()).c_str());
    ASSERT_TRUE(WIFEXITED(status)) << args;
    EXPECT_EQ(WEXITSTATUS(status), 2) << args;
    const std::string message = text_of(err);
    EXPECT_NE(message.find("another run is running in this folder"), std::string::npos) << args << ": " << message;
    EXPECT_NE(message.find(this_pid), std::string::npos) << args << ": " << message;
    EXPECT_EQ(text_of(dir / "checkpoint.bin"), "the other run's checkpoint") << args;
    EXPECT_EQ(text_of(dir / "case.toml"), text_of(quick)) << args;
    std::size_t files = 0;
    for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++files;
    EXPECT_EQ(files, 3u) << args << ": the refused run wrote into the folder";  // case.toml, checkpoint.bin, the lock
  }
}

// A second sweep in a folder is refused and named; a dry run beside a running sweep says so,
// and shows the case another process runs as `running`, with that process.
TEST(FolderLock, ASweepSaysWhatRunsInItsFolder) {
  const fs::path dir = fresh_folder("folder_lock_sweep");
  const std::string exe = CENTRIDEM_EXE;
  const std::string sweep = " sweep " + std::string(CENTRIDEM_SOURCE_DIR) + "/examples/paper/sweep-quick.toml --out " + dir.string();
  const fs::path out = centridem::testing::test_path("folder_lock_sweep_out.txt"), err = centridem::testing::test_path("folder_lock_sweep_err.txt");
  fs::create_directories(dir / "centrifugal_N5_L5");
  {
    const io::FolderLock running_sweep(dir, io::sweep_lock_name, "sweep");
    const io::FolderLock running_case(dir / "centrifugal_N5_L5", io::run_lock_name, "run");
    ASSERT_EQ(std::system((exe + sweep + " --dry-run > " + out.string() + " 2> " + err.string()).c_str()), 0) << text_of(err);
    const std::string plan = text_of(out);
    EXPECT_NE(plan.find("a sweep is running in " + dir.string() + ": " + this_pid), std::string::npos) << plan;
    EXPECT_NE(plan.find("centrifugal_N5_L5                    running"), std::string::npos) << plan;
    EXPECT_NE(plan.find("running centrifugal_N5_L5: " + this_pid), std::string::npos) << plan;
    EXPECT_NE(plan.find("centrifugal_N5_L3                    runs now"), std::string::npos) << plan;

    const int status = std::system((exe + sweep + " > /dev/null 2> " + err.string()).c_str());
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 2);
    const std::string message = text_of(err);
    EXPECT_NE(message.find("another sweep is running in this folder (" + this_pid), std::string::npos) << message;
    EXPECT_FALSE(fs::exists(dir / "sweep.json")) << "the refused sweep wrote its manifest";
  }
  ASSERT_EQ(std::system((exe + sweep + " --dry-run > " + out.string() + " 2> " + err.string()).c_str()), 0) << text_of(err);
  const std::string plan = text_of(out);
  EXPECT_EQ(plan.find("a sweep is running"), std::string::npos) << plan;
  EXPECT_NE(plan.find("centrifugal_N5_L5                    runs now"), std::string::npos) << plan;
}

// A lock file, taken just now or left by a killed holder, does not make a folder non-empty:
// a sweep into an empty folder and a run into a folder left so are accepted.
TEST(FolderLock, AFolderWithOnlyLockFilesCountsAsEmpty) {
  const fs::path dir = fresh_folder("folder_lock_empty");
  EXPECT_TRUE(io::holds_only_locks(dir));
  { std::ofstream(dir / io::run_lock_name) << "pid 1 on gone, since 2026-01-01 00:00 UTC: centridem run\n"; }
  EXPECT_TRUE(io::holds_only_locks(dir));
  { std::ofstream(dir / "profiles.csv") << "y\n"; }
  EXPECT_FALSE(io::holds_only_locks(dir));
  fs::remove(dir / "profiles.csv");

  // The sweep gets past its folder check (it holds its own lock there by then) and stops at
  // --only, which matches nothing; the folder is left as it was.
  const fs::path err = centridem::testing::test_path("folder_lock_empty_err.txt");
  const std::string command = std::string(CENTRIDEM_EXE) + " sweep " + CENTRIDEM_SOURCE_DIR +
                              "/examples/paper/sweep-quick.toml --out " + dir.string() + " --only no-such-case > /dev/null 2> " +
                              err.string();
  const int status = std::system(command.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const std::string message = text_of(err);
  EXPECT_EQ(message.find("is not empty"), std::string::npos) << message;
  EXPECT_NE(message.find("no case left to run matches"), std::string::npos) << message;
  EXPECT_TRUE(io::holds_only_locks(dir));
  EXPECT_FALSE(fs::exists(dir / io::sweep_lock_name));
}
