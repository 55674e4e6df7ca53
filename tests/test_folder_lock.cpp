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
#include "centridem/io/outputs.hpp"
#include "centridem/sweep/runner.hpp"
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
  ::close(ready[1]);  // so that the read below ends if the child dies without writing
  struct Reaper {      // the child goes, whatever the assertions below do
    pid_t pid;
    void kill() {
      if (pid <= 0) return;
      ::kill(pid, SIGKILL);
      ::waitpid(pid, nullptr, 0);
      pid = 0;
    }
    ~Reaper() { kill(); }
  } reaper{child};
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1) << "the child could not take the lock";
  const auto holder = io::folder_lock_holder(dir, io::run_lock_name);
  ASSERT_TRUE(holder);
  EXPECT_NE(holder->find("pid " + std::to_string(child) + " on "), std::string::npos) << *holder;
  EXPECT_THROW(io::FolderLock(dir, io::run_lock_name, "run"), io::CaseError);
  reaper.kill();
  EXPECT_TRUE(fs::exists(dir / io::run_lock_name)) << "a killed holder cannot remove its file";
  EXPECT_FALSE(io::folder_lock_holder(dir, io::run_lock_name)) << "but the kernel has released its lock";
  EXPECT_NO_THROW(io::FolderLock(dir, io::run_lock_name, "run"));
  ::close(ready[0]);
}

// `centridem run` into a folder another run holds is refused with status 2 before it writes
// anything, and told who holds it, whether it would resume there or start again (with or
// without --force).
TEST(FolderLock, ARunIsRefusedInAFolderAnotherRunHolds) {
  const fs::path dir = fresh_folder("folder_lock_run");
  const fs::path quick = fs::path(CENTRIDEM_SOURCE_DIR) / "examples" / "quick.toml";
  fs::copy_file(quick, dir / "case.toml");
  { std::ofstream(dir / "checkpoint.bin") << "the other run's checkpoint"; }
  const io::FolderLock other_run(dir, io::run_lock_name, "run");
  const fs::path err = centridem::testing::test_path("folder_lock_run_err.txt");
  const std::string exe = CENTRIDEM_EXE;
  for (const std::string& args : {" run --resume " + dir.string(), " run " + quick.string() + " --out " + dir.string() + " --force",
                                  " run " + quick.string() + " --out " + dir.string()}) {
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

// A run's folder check takes a folder with only a lock file as empty, and any other file as
// results to keep (unless --force).
TEST(FolderLock, ARunsFolderCheckLooksPastLockFiles) {
  const fs::path dir = fresh_folder("folder_lock_output");
  { std::ofstream(dir / io::run_lock_name) << "left by a run killed outright\n"; }
  EXPECT_NO_THROW(io::prepare_output_folder(dir, false));
  { std::ofstream(dir / "summary.json") << "{}"; }
  EXPECT_THROW(io::prepare_output_folder(dir, false), std::runtime_error);
  EXPECT_NO_THROW(io::prepare_output_folder(dir, true));
}

// A sweep leaves a case folder that another process runs in as it is: the case fails at once
// with the holder named, and its summary and log are untouched.
TEST(FolderLock, ASweepLeavesACaseFolderAnotherProcessRunsIn) {
  const fs::path dir = fresh_folder("folder_lock_case");
  { std::ofstream(dir / "summary.json") << "the other run's"; }
  { std::ofstream(dir / "run.log") << "the other run's log"; }
  sweep::Plan plan;
  sweep::Task t;
  t.name = "busy";
  t.args = {"--version"};  // never started
  t.out = dir;
  t.log = dir / "run.log";
  plan.tasks.push_back(t);
  const io::FolderLock other_run(dir, io::run_lock_name, "run");
  const sweep::Events events;
  const auto results = sweep::run_local(plan, CENTRIDEM_EXE, 1, events);
  ASSERT_EQ(results.size(), 1u);
  EXPECT_FALSE(results[0].ok);
  EXPECT_NE(results[0].error.find("another process is running it (" + this_pid), std::string::npos) << results[0].error;
  EXPECT_EQ(text_of(dir / "summary.json"), "the other run's");
  EXPECT_EQ(text_of(dir / "run.log"), "the other run's log");
}
