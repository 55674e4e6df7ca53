// Checkpoints: an interrupted run resumed from its checkpoint ends bit for bit where an
// uninterrupted one does; damaged checkpoints are refused and the previous one is used; a
// full disk leaves result files and checkpoints as they were and says so.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <set>
#include <thread>

#include "centridem/io/binary.hpp"
#include "centridem/io/case.hpp"
#include "centridem/io/outputs.hpp"
#include "centridem/scenario/chute.hpp"
#include "centridem/study/chute_run.hpp"
#include "helpers.hpp"

using namespace centridem;
namespace fs = std::filesystem;

namespace {

const std::vector<std::string> tiny_box{"domain.flowing_particles=150", "domain.length_x_d=5",
                                        "domain.length_z_d=3", "domain.top_wall_d=60"};

// One settled packing for every test here: compaction is the slow part and not under test.
struct TemporaryFile {
  fs::path path;
  ~TemporaryFile() { fs::remove(path); }
};

const fs::path& shared_packing() {
  static const TemporaryFile file{[] {
    // One file per process: ctest runs the tests of this file in parallel processes.
    const fs::path f = fs::temp_directory_path() / ("centridem-test-ckpt-packing-" + std::to_string(getpid()) + ".bin");
    const io::Case c = io::parse_case("", "tiny.toml", tiny_box);
    System s = scenario::build_chute(c);
    Engine engine(s, c.run.skin_d * c.material.diameter);
    scenario::settle(engine, c);
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
      s.particles.set_velocity(i, {});
      s.particles.set_spin(i, {});
    }
    scenario::save_packing(s, f);
    return f;
  }()};
  return file.path;
}

io::Case tiny_case() {
  auto sets = tiny_box;
  sets.insert(sets.end(), {"field.N=20", "field.log_R_over_H0=3", "run.steady=fixed", "run.steady_time=0.006",
                           "run.measure_time=0.002", "run.measure_snapshots=4", "run.packing=" + shared_packing().string()});
  return io::parse_case("", "tiny.toml", sets);
}

std::string bytes_of(const fs::path& f) {
  std::ifstream in(f, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path fresh_dir(const std::string& name) {
  const auto dir = centridem::testing::test_path(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// While alive, writes past `bytes` fail as on a full disk (EFBIG rather than ENOSPC, with
// no special file system needed); SIGXFSZ, which would end the process, is ignored.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &saved_);
    previous_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    rlimit limit = saved_;
    limit.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &limit);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &saved_);
    std::signal(SIGXFSZ, previous_handler_);
  }
  FileSizeLimit(const FileSizeLimit&) = delete;
  FileSizeLimit& operator=(const FileSizeLimit&) = delete;

 private:
  rlimit saved_{};
  void (*previous_handler_)(int) = nullptr;
};

// Runs f, which must throw std::runtime_error; returns its message.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error";
  return {};
}

}  // namespace

TEST(FullDisk, ResultFileKeepsItsPreviousContentAndTheErrorSaysWhy) {
  const fs::path dir = fresh_dir("full-disk-result");
  const fs::path file = dir / "summary.json";
  io::write_file_atomic(file, "{\"mu_eff\": 0.4452}\n");
  std::string message;
  {
    FileSizeLimit limit(4096);
    message = error_of([&] { io::write_file_atomic(file, std::string(200000, 'x')); });
  }
  EXPECT_NE(message.find("disk full"), std::string::npos) << message;
  EXPECT_NE(message.find(file.string()), std::string::npos) << message;
  EXPECT_EQ(bytes_of(file), "{\"mu_eff\": 0.4452}\n");
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
}

TEST(FullDisk, CheckpointWriteFailsCleanlyAndTheLastGoodOneStillLoads) {
  const fs::path dir = fresh_dir("full-disk-ckpt");
  const fs::path file = dir / "checkpoint.bin";
  constexpr char magic[9] = "CDEMTEST";
  io::BinaryWriter small;
  small.put_vector(std::vector<double>(10, 1.5));
  small.write(file, magic);
  small.write(file, magic);  // now with a .prev as well
  const std::string good = bytes_of(file), previous = bytes_of(file.string() + ".prev");
  io::BinaryWriter big;
  big.put_vector(std::vector<double>(100000, 2.5));
  std::string message;
  {
    FileSizeLimit limit(4096);
    message = error_of([&] { big.write(file, magic); });
  }
  EXPECT_NE(message.find("disk full"), std::string::npos) << message;
  EXPECT_EQ(bytes_of(file), good);
  EXPECT_EQ(bytes_of(file.string() + ".prev"), previous);
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
  io::BinaryReader back(file, magic);
  EXPECT_EQ(back.get_vector<double>(), std::vector<double>(10, 1.5));
}

namespace {

struct ResumeComparison {
  study::ChuteResult reference, resumed;
  std::string interruption;  // the Interrupted message
};

// Runs case c whole; then again, stopped at the first stop check where stop(checks so far,
// measurement samples so far) holds, and resumed from the checkpoint. The two final states
// must be the same bits.
ResumeComparison interrupt_and_resume(const io::Case& c, const std::string& name,
                                      const std::function<bool(int, int)>& stop) {
  const auto dir = fresh_dir(name);
  study::RunOptions whole;
  whole.final_state = dir / "whole.bin";
  ResumeComparison out;
  out.reference = study::run_chute(c, whole);

  study::RunOptions first;
  first.checkpoint = dir / "checkpoint.bin";
  first.final_state = dir / "resumed.bin";
  int checks = 0, measurement_samples = 0;
  first.progress = [&](const run::Progress& p) { measurement_samples += p.phase == "measurement"; };
  first.stop_requested = [&] { return stop(++checks, measurement_samples); };
  try {
    study::run_chute(c, first);
    ADD_FAILURE() << "the run was not interrupted";
  } catch (const run::Interrupted& e) {
    out.interruption = e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "resumed.bin"));

  study::RunOptions second = first;
  second.stop_requested = {};
  second.progress = {};
  second.resume = true;
  out.resumed = study::run_chute(c, second);
  EXPECT_EQ(bytes_of(dir / "whole.bin"), bytes_of(dir / "resumed.bin"));
  EXPECT_EQ(out.resumed.steps, out.reference.steps);
  EXPECT_EQ(out.resumed.mu_eff, out.reference.mu_eff);
  EXPECT_EQ(out.resumed.timeseries.size(), out.reference.timeseries.size());
  fs::remove_all(dir);
  return out;
}

}  // namespace

TEST(Checkpoint, InterruptedRunResumesBitForBit) {
  // Stopped at the second stop check, in the middle of the flow.
  const auto r = interrupt_and_resume(tiny_case(), "ckpt", [](int checks, int) { return checks == 2; });
  EXPECT_NE(r.interruption.find("of flow"), std::string::npos) << r.interruption;
}

// A law with contact history: the springs are in the checkpoint, and the resumed run goes on
// with them to the same bits.
TEST(Checkpoint, RunWithContactHistoryResumesBitForBit) {
  for (const char* model : {"linear-spring", "hertz-mindlin"}) {
    const io::Case c = io::parse_case("", "tiny.toml", [&] {
      auto sets = tiny_box;
      sets.insert(sets.end(), {"field.N=20", "run.steady=fixed", "run.steady_time=0.006", "run.measure_time=0.002",
                               "run.measure_snapshots=4", "run.packing=" + shared_packing().string(),
                               std::string("contact.model=") + model, "contact.rolling=epsd"});
      return sets;
    }());
    interrupt_and_resume(c, std::string("ckpt-") + model, [](int checks, int) { return checks == 3; });
  }
}

TEST(Checkpoint, RunInterruptedInTheMiddleOfTheMeasurementResumesItBitForBit) {
  io::Case c = tiny_case();
  c.output.timeseries_interval = 0.0005;  // four samples, so four stop checks, in the measurement
  const auto r = interrupt_and_resume(c, "ckpt-measure", [](int, int samples) { return samples == 2; });
  EXPECT_NE(r.interruption.find("through the measurement"), std::string::npos) << r.interruption;
  EXPECT_EQ(r.resumed.basal_force_ratio_error, r.reference.basal_force_ratio_error);
  EXPECT_EQ(r.resumed.profiles.phi, r.reference.profiles.phi);
  EXPECT_EQ(r.resumed.profiles.sxy, r.reference.profiles.sxy);
  EXPECT_EQ(r.resumed.contacts_per_particle, r.reference.contacts_per_particle);
  EXPECT_EQ(r.resumed.balance.force_ratio, r.reference.balance.force_ratio);
  EXPECT_EQ(r.resumed.balance.mu, r.reference.balance.mu);
}

// Checkpoints of the previous format (CDEMCK03, without the centre-of-mass sums) written in
// the middle of a measurement still resume: to the same final state, with the body-force
// balance from the snapshots after the resume.
TEST(Checkpoint, OlderFormatWithoutTheCentreOfMassStillResumes) {
  io::Case c = tiny_case();
  c.output.timeseries_interval = 0.0005;
  const auto dir = fresh_dir("ckpt-03");
  study::RunOptions whole;
  whole.final_state = dir / "whole.bin";
  const auto reference = study::run_chute(c, whole);

  study::RunOptions first;
  first.checkpoint = dir / "checkpoint.bin";
  first.final_state = dir / "resumed.bin";
  int samples = 0;
  first.progress = [&](const run::Progress& p) { samples += p.phase == "measurement"; };
  first.stop_requested = [&] { return samples == 2; };
  EXPECT_THROW(study::run_chute(c, first), run::Interrupted);
  // The same checkpoint as format 03 wrote it: its last fields (two Vec3 and an int, the
  // contact history's count, zero for `linear`, the phase position: two step counts and two
  // Vec3, and the split state's length, zero on one process) dropped. It was written at a
  // sample, where the position follows from the rest.
  std::string bytes = bytes_of(dir / "checkpoint.bin");
  const std::size_t newer =
      2 * sizeof(Vec3) + sizeof(int) + sizeof(std::uint64_t) + 2 * sizeof(long long) + 2 * sizeof(Vec3) + sizeof(std::uint64_t);
  std::string older = "CDEMCK03" + bytes.substr(8, bytes.size() - 16 - newer);
  const std::uint64_t sum = io::fnv1a(older.data(), older.size());
  older.append(reinterpret_cast<const char*>(&sum), sizeof sum);
  std::ofstream(dir / "checkpoint.bin", std::ios::binary) << older;
  fs::remove(dir / "checkpoint.bin.prev");

  study::RunOptions second = first;
  second.stop_requested = {};
  second.progress = {};
  second.resume = true;
  const auto resumed = study::run_chute(c, second);
  EXPECT_EQ(bytes_of(dir / "whole.bin"), bytes_of(dir / "resumed.bin"));
  EXPECT_EQ(resumed.mu_eff, reference.mu_eff);
  // Fewer snapshots; this tiny flow still accelerates through its measurement, so the Coriolis
  // part of the balance moves by about 1% between the two averages.
  EXPECT_NE(resumed.balance.force_ratio, reference.balance.force_ratio);
  EXPECT_NEAR(resumed.balance.force_ratio, reference.balance.force_ratio, 0.02);
  EXPECT_NEAR(resumed.balance.mu, reference.balance.mu, 0.02);
  fs::remove_all(dir);
}

TEST(Checkpoint, WrittenEverySetIntervalOfSimulatedTime) {
  io::Case c = tiny_case();
  c.output.timeseries_interval = 0.0005;  // samples, where a due checkpoint is written
  const auto dir = fresh_dir("ckpt-interval");
  auto checkpoints_written = [&](double time_interval) {
    study::RunOptions opt;
    opt.checkpoint = dir / "checkpoint.bin";
    opt.checkpoint_time_interval = time_interval;
    std::set<fs::file_time_type> writes;
    opt.progress = [&](const run::Progress&) {
      if (fs::exists(opt.checkpoint)) writes.insert(fs::last_write_time(opt.checkpoint));
    };
    study::run_chute(c, opt);
    fs::remove(opt.checkpoint);
    return writes.size();
  };
  // Without a time interval (and with the default 600 s of wall time): the one at the start
  // of the flow and the one at the start of the measurement. With 0.002 s over 0.006 s of
  // flow: at least those at 0.002 s and 0.004 s as well (the progress reports, which look
  // at the file, see at most one write between two samples).
  const std::size_t plain = checkpoints_written(0.0), timed = checkpoints_written(0.002);
  EXPECT_EQ(plain, 2u);
  EXPECT_GE(timed, plain + 2);
  fs::remove_all(dir);
}

TEST(Checkpoint, DamagedCheckpointsAreRefused) {
  const auto dir = fresh_dir("ckpt-damage");
  const auto file = dir / "x.bin";
  io::BinaryWriter w;
  w.put(1.5);
  w.put_vector(std::vector<double>(100, 2.0));
  w.write(file, "CDEMCK01");
  EXPECT_NO_THROW(io::BinaryReader(file, "CDEMCK01"));
  const std::string good = bytes_of(file);
  auto expect_refused = [&](const std::string& content, const char* why) {
    { std::ofstream(file, std::ios::binary) << content; }
    try {
      io::BinaryReader r(file, "CDEMCK01");
      ADD_FAILURE() << "accepted a damaged file (" << why << ")";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos) << e.what();
    }
  };
  std::string flipped = good;
  flipped[40] ^= 0x10;
  expect_refused(flipped, "flipped byte");
  expect_refused(good.substr(0, good.size() / 2), "truncated");
  expect_refused("", "empty");
  std::string foreign = good;
  foreign[7] = '9';
  expect_refused(foreign, "other magic");
  fs::remove_all(dir);
}

TEST(Checkpoint, CorruptCheckpointFallsBackToThePreviousOne) {
  const io::Case c = tiny_case();
  const auto dir = fresh_dir("ckpt-prev");
  study::RunOptions first;
  first.checkpoint = dir / "checkpoint.bin";
  int polls = 0;
  first.stop_requested = [&] { return ++polls == 2; };
  EXPECT_THROW(study::run_chute(c, first), run::Interrupted);
  ASSERT_TRUE(fs::exists(dir / "checkpoint.bin.prev"));
  fs::resize_file(dir / "checkpoint.bin", 100);  // a crash mid-write of the newest one
  study::RunOptions second = first;
  second.stop_requested = {};
  second.resume = true;
  second.final_state = dir / "resumed.bin";
  ::testing::internal::CaptureStderr();
  const auto r = study::run_chute(c, second);
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("previous checkpoint"), std::string::npos) << err;
  EXPECT_GT(r.steps, 0);

  study::RunOptions whole;
  whole.final_state = dir / "whole.bin";
  study::run_chute(c, whole);
  EXPECT_EQ(bytes_of(dir / "whole.bin"), bytes_of(dir / "resumed.bin"));
  fs::remove_all(dir);
}

TEST(Checkpoint, KilledCommandResumesToTheSameFinalState) {
  const auto dir = fresh_dir("kill");
  const std::string common = std::string(" --set domain.flowing_particles=150 --set domain.length_x_d=5") +
                             " --set domain.length_z_d=3 --set domain.top_wall_d=60 --set run.steady=fixed" +
                             " --set run.steady_time=0.03 --set run.measure_time=0.002 --set run.measure_snapshots=2" +
                             " --set output.plots=false --set output.vtu_interval=0 --set run.threads=1" +
                             " --set run.packing=" + shared_packing().string();
  const std::string exe = CENTRIDEM_EXE, case_file = std::string(CENTRIDEM_SOURCE_DIR) + "/examples/quick.toml";
  ASSERT_EQ(std::system((exe + " run " + case_file + " --out " + (dir / "whole").string() + common + " > /dev/null 2>&1").c_str()), 0);

  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const std::string cmd = "exec " + exe + " run " + case_file + " --out " + (dir / "killed").string() + common +
                            " --checkpoint-interval 0.05 > /dev/null 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  // Kill it once it has written a checkpoint during the flow (a .prev exists then). The
  // deadline is generous: on a loaded machine this took over a minute.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(600);
  while (!fs::exists(dir / "killed" / "checkpoint.bin.prev") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(pid, SIGKILL);
  ASSERT_TRUE(fs::exists(dir / "killed" / "checkpoint.bin.prev")) << "no second checkpoint within 600 s";
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the run finished before it could be killed";
  EXPECT_FALSE(fs::exists(dir / "killed" / "summary.json"));
  ASSERT_EQ(std::system((exe + " run --resume " + (dir / "killed").string() + " > /dev/null 2>&1").c_str()), 0);
  EXPECT_EQ(bytes_of(dir / "whole" / "state.bin"), bytes_of(dir / "killed" / "state.bin"));
  fs::remove_all(dir);
}
