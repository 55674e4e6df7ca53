#include "centridem/sweep/runner.hpp"

#include <fcntl.h>
#include <fnmatch.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <toml++/toml.h>

#include "centridem/io/folder_lock.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace centridem::sweep {

namespace {

volatile std::sig_atomic_t g_interrupted = 0;
void on_signal(int) { g_interrupted = 1; }

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream buf;
  buf << in.rdbuf();
  return buf.str();
}

// The case as run, without the keys a sweep chooses per machine (threads, packing path) and
// without its start: a start state only shortens the transient, which the steady-state
// detector leaves out of the measurement. A clock continued from the start (run.start_time)
// does count: with a fixed measurement it says when the flow is measured. Its 0 is left out,
// as cases written before the key had it.
std::optional<std::string> comparable_case(const std::string& toml_text) {
  try {
    toml::table t = toml::parse(toml_text);
    // Keys added since the text was written take their defaults, as parsing it would give.
    static const toml::table defaults = toml::parse(io::case_to_toml(io::parse_case("", "defaults")));
    for (const auto& [section, keys] : defaults) {
      if (!t.contains(section)) t.insert(section, toml::table{});
      auto* have = t[section].as_table();
      if (!have) continue;
      for (const auto& [name, value] : *keys.as_table())
        if (!have->contains(name)) have->insert(name, value);
    }
    if (auto* run = t["run"].as_table()) {
      for (const char* key : {"threads", "packing", "start_state", "start_velocity_scale"}) run->erase(key);
      if (run->get("start_time") && run->get("start_time")->value_or(0.0) == 0.0) run->erase("start_time");
    }
    std::ostringstream os;
    os << t;
    return os.str();
  } catch (const toml::parse_error&) {
    return std::nullopt;
  }
}

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : s) {
    h ^= ch;
    h *= 1099511628211ull;
  }
  return h;
}

// The child's own diagnosis: its last "error: " line.
// A log's non-empty lines as a reader of the terminal saw them: a progress line redrawn in
// place with \r counts as its last drawing.
std::vector<std::string> log_lines(const fs::path& log) {
  std::istringstream in(read_text(log));
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto cr = line.rfind('\r');
    if (cr != std::string::npos) line = line.substr(cr + 1);
    if (line.find_first_not_of(" \t") != std::string::npos) lines.push_back(line);
  }
  return lines;
}

std::string error_from_log(const fs::path& log) {
  const auto lines = log_lines(log);
  for (auto it = lines.rbegin(); it != lines.rend(); ++it)
    if (it->rfind("error: ", 0) == 0) return it->substr(7);
  return lines.empty() ? "" : lines.back();
}

}  // namespace

bool interrupted() { return g_interrupted != 0; }

InterruptGuard::InterruptGuard() {
  g_interrupted = 0;
  struct sigaction sa{};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}
InterruptGuard::~InterruptGuard() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

nlohmann::json to_json(const Task& t) {
  return {{"kind", t.kind == Task::Kind::packing ? "packing" : "case"}, {"name", t.name}, {"args", t.args},
          {"fallback_args", t.fallback_args}, {"out", t.out.string()}, {"log", t.log.string()},
          {"depends_on", t.depends_on}};
}

Task task_from_json(const nlohmann::json& j) {
  Task t;
  t.kind = j.at("kind") == "packing" ? Task::Kind::packing : Task::Kind::case_run;
  t.name = j.at("name");
  t.args = j.at("args").get<std::vector<std::string>>();
  t.fallback_args = j.at("fallback_args").get<std::vector<std::string>>();
  t.out = j.at("out").get<std::string>();
  t.log = j.at("log").get<std::string>();
  t.depends_on = j.at("depends_on");
  return t;
}

nlohmann::json to_json(const TaskResult& r) {
  return {{"ok", r.ok}, {"error", r.error}, {"seconds", r.seconds}, {"rank", r.rank}};
}

TaskResult result_from_json(const nlohmann::json& j) {
  return {j.at("ok"), j.at("error"), j.at("seconds"), j.at("rank")};
}

namespace {

const io::Case& default_case() {
  static const io::Case defaults = io::parse_case("", "defaults");
  return defaults;
}

// Whether the case's contact law is the default one: a packing settled with it keeps the key
// it had before the [contact] keys existed.
bool default_contact(const io::Case& c) {
  io::Case same = c;
  same.contact = default_case().contact;
  return io::case_to_toml(same) == io::case_to_toml(c);
}

}  // namespace

std::string packing_key(const io::Case& c) {
  const toml::table all = toml::parse(io::case_to_toml(c));
  toml::table key;
  key.insert("material", *all["material"].as_table());
  key.insert("domain", *all["domain"].as_table());
  if (!default_contact(c)) key.insert("contact", *all["contact"].as_table());
  key.insert("field", toml::table{{"slope_deg", c.field.slope_deg}});
  toml::table run;
  for (const char* name : {"seed", "dt", "dt_fraction", "skin_d", "settle_tolerance", "settle_max_time"})
    run.insert(name, *all["run"][name].node());
  key.insert("run", std::move(run));
  std::ostringstream os;
  os << key;
  return os.str();
}

std::string packing_id(const io::Case& c) { return fmt::format("{:016x}", fnv1a(packing_key(c))); }

std::vector<std::string> legacy_packing_ids(const io::Case& c) {
  io::Case k = default_case();
  k.material = c.material;
  k.contact = c.contact;
  k.domain = c.domain;
  k.field.slope_deg = c.field.slope_deg;
  k.run.seed = c.run.seed;
  k.run.dt = c.run.dt;
  k.run.dt_fraction = c.run.dt_fraction;
  k.run.skin_d = c.run.skin_d;
  k.run.settle_tolerance = c.run.settle_tolerance;
  k.run.settle_max_time = c.run.settle_max_time;
  toml::table key = toml::parse(io::case_to_toml(k));
  if (default_contact(k)) key.erase("contact");
  for (const char* other : {"collapse", "apparatus", "body", "region"}) key.erase(other);
  std::vector<std::string> ids;
  auto* run = key["run"].as_table();
  run->erase("experiment");
  for (const bool with_start_time : {false, true}) {
    if (!with_start_time) run->erase("start_time");
    else run->insert("start_time", 0.0);
    std::ostringstream os;
    os << key;
    ids.push_back(fmt::format("{:016x}", fnv1a(os.str())));
  }
  return ids;
}

bool packing_file_ok(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  char magic[8];
  std::uint64_t n = 0;
  in.read(magic, sizeof magic);
  in.read(reinterpret_cast<char*>(&n), sizeof n);
  if (!in || std::memcmp(magic, "CDEMPK02", 8) != 0 || n > (1ull << 32)) return false;
  std::error_code ec;
  const auto size = fs::file_size(file, ec);
  return !ec && size == 16 + n * (11 * sizeof(double) + 1);
}

std::optional<std::string> summary_problem(const fs::path& case_dir, const io::Case* expected) {
  const fs::path file = case_dir / "summary.json";
  if (!fs::exists(file)) return "missing";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_text(file));
  } catch (const nlohmann::json::parse_error&) {
    return "summary.json does not parse (partial or damaged)";
  }
  if (!j.is_object() || !j.contains("I_fit") || !j.contains("case_toml") || !j["case_toml"].is_string())
    return "summary.json is incomplete";
  if (!expected) return std::nullopt;
  const auto have = comparable_case(j["case_toml"].get<std::string>());
  if (!have) return "summary.json is incomplete";
  if (*have != *comparable_case(io::case_to_toml(*expected)))
    return "summary.json is of another case (the sweep or its base case changed)";
  return std::nullopt;
}

Plan plan_sweep(const Sweep& s, const fs::path& dir, const PlanOptions& o) {
  Plan p;
  p.packing_of.resize(s.cases.size());
  std::vector<Task> packings, cases;
  std::map<std::string, int> packing_task;  // id -> index in packings, -1 = reuse the file
  std::map<std::string, std::size_t> case_task;  // name -> index in cases
  std::vector<std::pair<std::size_t, std::string>> waits_for;  // index in cases, the case it starts from
  std::set<std::string> finished;
  const std::string threads = fmt::format("run.threads={}", o.threads);
  for (std::size_t i = 0; i < s.cases.size(); ++i) {
    const SweepCase& sc = s.cases[i];
    const fs::path case_dir = dir / sc.name;
    const bool own_packing = !sc.c.run.packing.empty();
    std::string id = packing_id(sc.c);
    // A packing settled under an old id is used as it is.
    if (!own_packing && !o.force && !packing_file_ok(dir / "packings" / ("packing-" + id + ".bin")))
      for (const std::string& legacy : legacy_packing_ids(sc.c))
        if (packing_file_ok(dir / "packings" / ("packing-" + legacy + ".bin"))) {
          id = legacy;
          break;
        }
    const fs::path packing = own_packing ? fs::path() : dir / "packings" / ("packing-" + id + ".bin");
    p.packing_of[i] = packing;
    const auto problem = summary_problem(case_dir, &sc.c);
    if (!problem && !o.force) {
      p.finished.push_back(sc.name);
      finished.insert(sc.name);
      continue;
    }
    // An interrupted run of this very case continues from its checkpoint.
    const bool resume = !o.force && problem == "missing" && fs::exists(case_dir / "checkpoint.bin") &&
                        comparable_case(read_text(case_dir / "case.toml")) == comparable_case(io::case_to_toml(sc.c));
    if (resume) {
      // Where it stopped: its log's last line, the interruption's note or its latest progress.
      const std::string last = last_log_line(case_dir / "run.log");
      p.rerun.emplace_back(sc.name, "interrupted: resumes from its checkpoint" + (last.empty() ? "" : " (its log ends: " + last + ")"));
    }
    else if (!problem) p.rerun.emplace_back(sc.name, "--force");
    else if (*problem != "missing") p.rerun.emplace_back(sc.name, *problem);
    Task t;
    t.kind = Task::Kind::case_run;
    t.name = sc.name;
    t.out = case_dir;
    t.log = case_dir / "run.log";
    t.args = {"run", s.base.string()};
    for (const auto& ov : sc.overrides) t.args.insert(t.args.end(), {"--set", ov});
    t.args.insert(t.args.end(), {"--set", threads});
    if (!own_packing) {
      t.args.insert(t.args.end(), {"--set", "run.packing=" + toml_string(packing.string())});
      auto it = packing_task.find(id);
      if (it == packing_task.end()) {
        int index = -1;
        if (o.force || !packing_file_ok(packing)) {
          Task b;
          b.kind = Task::Kind::packing;
          b.name = "packing-" + id;
          b.out = packing;
          b.log = dir / "packings" / ("packing-" + id + ".log");
          b.args = {"sweep-packing", s.base.string()};
          for (const auto& ov : sc.overrides) b.args.insert(b.args.end(), {"--set", ov});
          // A packing starts no clock: a continued case's run.start_time is not its business.
          b.args.insert(b.args.end(), {"--set", "run.start_time=0", "--set", threads, "--out", packing.string()});
          index = static_cast<int>(packings.size());
          packings.push_back(std::move(b));
        }
        it = packing_task.emplace(id, index).first;
      }
      t.depends_on = it->second;
    }
    if (!sc.start_from.empty()) {
      std::string scale = fmt::format("{}", sc.start_velocity_scale);
      if (scale.find_first_of(".e") == std::string::npos) scale += ".0";
      t.args.insert(t.args.end(), {"--set", "run.start_state=" + toml_string((dir / sc.start_from / "state.bin").string()),
                                   "--set", "run.start_velocity_scale=" + scale});
    }
    t.args.insert(t.args.end(), {"--out", case_dir.string(), "--force"});
    if (resume) {
      t.fallback_args = std::move(t.args);
      t.args = {"run", "--resume", case_dir.string()};
    }
    if (!sc.start_from.empty()) waits_for.emplace_back(cases.size(), sc.start_from);
    case_task.emplace(sc.name, cases.size());
    cases.push_back(std::move(t));
  }
  // A case that starts from another waits for it; that one waits for the packing.
  for (const auto& [k, from] : waits_for) {
    if (finished.count(from)) {
      if (!fs::exists(dir / from / "state.bin"))
        p.blocked.emplace_back(cases[k].name, fmt::format("it starts from the final state of {}, which is finished but "
                                                          "has no {}: rerun that case with --force --only {}",
                                                          from, (dir / from / "state.bin").string(), from));
      continue;
    }
    cases[k].depends_on = static_cast<int>(packings.size() + case_task.at(from));
  }
  p.tasks = std::move(packings);
  p.tasks.insert(p.tasks.end(), std::make_move_iterator(cases.begin()), std::make_move_iterator(cases.end()));
  return p;
}

pid_t spawn_task(const fs::path& exe, const Task& t) {
  if (t.kind == Task::Kind::case_run) {
    // A case folder another process is running in is left as it is (its run would refuse this
    // one anyway, but only after the old summary and the log had gone).
    if (const auto holder = io::folder_lock_holder(t.out, io::run_lock_name))
      throw std::runtime_error(fmt::format("another process is running it ({}); its folder was left as it is", *holder));
    fs::create_directories(t.out);
    fs::remove(t.out / "summary.json");  // complete only once this run has finished
  } else {
    fs::create_directories(t.out.parent_path());
    fs::remove(t.out);
  }
  fs::create_directories(t.log.parent_path());
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, t.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<std::string> argv_s{exe.string()};
  argv_s.insert(argv_s.end(), t.args.begin(), t.args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  // A case is a process of its own, not a member of the sweep's MPI job (were it launched by
  // mpirun, `centridem run` would split itself over the job's processes): the launcher's
  // variables stay out of its environment.
  std::vector<char*> env;
  for (char** e = environ; *e; ++e) {
    const std::string_view v(*e);
    if (!v.starts_with("OMPI_") && !v.starts_with("PMIX_") && !v.starts_with("PMI_")) env.push_back(*e);
  }
  env.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), env.data());
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error(fmt::format("cannot start {}: {}", exe.string(), std::strerror(rc)));
  return pid;
}

TaskResult judge_task(const Task& t, int status, double seconds) {
  TaskResult r;
  r.seconds = seconds;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    if (t.kind == Task::Kind::packing) {
      r.ok = packing_file_ok(t.out);
      if (!r.ok) r.error = "finished without a complete packing file " + t.out.string();
    } else if (const auto problem = summary_problem(t.out, nullptr)) {
      r.error = "finished without a valid summary.json (" + *problem + ")";
    } else {
      r.ok = true;
    }
    return r;
  }
  const std::string why = error_from_log(t.log);
  constexpr int run_interrupted = 3;  // `centridem run` stopped by a signal, with a checkpoint
  if ((WIFEXITED(status) && WEXITSTATUS(status) == run_interrupted) ||
      (WIFSIGNALED(status) && (WTERMSIG(status) == SIGINT || WTERMSIG(status) == SIGTERM)))
    r.error = "interrupted";  // Ctrl-C or a batch system's stop: resumed by the next run
  else if (WIFSIGNALED(status))
    r.error = fmt::format("killed by signal {} ({}){}", WTERMSIG(status), strsignal(WTERMSIG(status)),
                          why.empty() ? "" : "; last output: " + why);
  else
    r.error = why.empty() ? fmt::format("exit status {}", WEXITSTATUS(status)) : why;
  return r;
}

pid_t ChildSet::start(const fs::path& exe, const Task& t, std::size_t id) {
  exe_ = exe;
  const pid_t pid = spawn_task(exe, t);
  running_.push_back({pid, id, t, now_seconds()});
  return pid;
}

std::optional<std::pair<std::size_t, TaskResult>> ChildSet::reap() {
  for (std::size_t k = 0; k < running_.size();) {
    int status = 0;
    if (waitpid(running_[k].pid, &status, WNOHANG) != running_[k].pid) {
      ++k;
      continue;
    }
    Running done = std::move(running_[k]);
    running_.erase(running_.begin() + static_cast<std::ptrdiff_t>(k));
    TaskResult r = judge_task(done.task, status, now_seconds() - done.start);
    if (!r.ok && r.error != "interrupted" && !done.task.fallback_args.empty()) {
      Task again = done.task;
      again.args = std::move(again.fallback_args);
      again.fallback_args.clear();
      std::error_code ec;  // keep the failed attempt's log beside the new one
      fs::rename(again.log, fs::path(again.log.string() + ".resume-failed"), ec);
      try {
        const pid_t pid = spawn_task(exe_, again);
        running_.push_back({pid, done.id, std::move(again), done.start});
        continue;  // running_[k] is now the next child
      } catch (const std::exception& e) {
        r.error += std::string("; then ") + e.what();
      }
    }
    return std::pair{done.id, r};
  }
  return std::nullopt;
}

void ChildSet::terminate() {
  for (const auto& r : running_) ::kill(r.pid, SIGTERM);
}

void ChildSet::kill_all() {
  for (const auto& r : running_) ::kill(r.pid, SIGTERM);
  for (const auto& r : running_) {
    int status = 0;
    waitpid(r.pid, &status, 0);
  }
  running_.clear();
}

Scheduler::Scheduler(const Plan& plan, const Events& events)
    : plan_(plan),
      events_(events),
      state_(plan.tasks.size(), State::waiting),
      results_(plan.tasks.size()),
      started_at_(plan.tasks.size(), 0.0),
      last_report_(now_seconds()) {
  // Each task lengthens the chains of all the tasks above it by one. (A plan's dependencies
  // form a forest: one start per task, and no cycle.)
  chain_.assign(plan.tasks.size(), 1);
  for (std::size_t i = 0; i < plan.tasks.size(); ++i) {
    std::size_t length = 1;
    for (int up = plan.tasks[i].depends_on; up >= 0 && length <= plan.tasks.size(); up = plan.tasks[static_cast<std::size_t>(up)].depends_on) {
      ++length;
      chain_[static_cast<std::size_t>(up)] = std::max(chain_[static_cast<std::size_t>(up)], length);
    }
  }
}

std::optional<std::size_t> Scheduler::next() {
  std::optional<std::size_t> pick;
  for (std::size_t i = 0; i < plan_.tasks.size(); ++i) {
    if (state_[i] != State::waiting) continue;
    const int dep = plan_.tasks[i].depends_on;
    if (dep >= 0 && state_[static_cast<std::size_t>(dep)] != State::finished) continue;
    if (dep >= 0 && !results_[static_cast<std::size_t>(dep)].ok) {
      state_[i] = State::running;
      const Task& before = plan_.tasks[static_cast<std::size_t>(dep)];
      const std::string& why = results_[static_cast<std::size_t>(dep)].error;
      const std::string what = before.kind == Task::Kind::packing ? "its packing failed: "
                                                                  : "it starts from " + before.name + ", which failed: ";
      finish(i, {false, why == "interrupted" ? why : what + why, 0, 0});
      continue;
    }
    if (!pick || chain_[i] > chain_[*pick]) pick = i;
  }
  if (pick) {
    state_[*pick] = State::running;
    started_at_[*pick] = now_seconds();
  }
  return pick;
}

void Scheduler::report_progress() {
  if (!events_.progress || !(events_.progress_interval > 0)) return;
  const double now = now_seconds();
  if (now - last_report_ < events_.progress_interval) return;
  last_report_ = now;
  for (std::size_t i = 0; i < state_.size(); ++i)
    if (state_[i] == State::running) events_.progress(i, last_log_line(plan_.tasks[i].log), now - started_at_[i]);
}

std::string last_log_line(const fs::path& file) {
  const auto lines = log_lines(file);
  std::string out;
  for (const char ch : lines.empty() ? std::string() : lines.back())
    if (!(ch == ' ' && (out.empty() || out.back() == ' '))) out += ch;
  while (!out.empty() && std::isspace(static_cast<unsigned char>(out.back()))) out.pop_back();
  return out;
}

void Scheduler::finish(std::size_t task, const TaskResult& r) {
  if (state_[task] == State::finished) return;
  state_[task] = State::finished;
  results_[task] = r;
  ++finished_;
  if (events_.finished) events_.finished(task, r);
}

void Scheduler::fail_unfinished(const std::string& why) {
  for (std::size_t i = 0; i < state_.size(); ++i)
    if (state_[i] != State::finished) {
      state_[i] = State::finished;
      results_[i] = {false, why, 0, 0};
      ++finished_;
    }
}

std::vector<TaskResult> Scheduler::results() const { return results_; }

bool stop_if_interrupted(ChildSet& kids, Scheduler& sched) {
  if (!interrupted()) return false;
  kids.kill_all();
  sched.fail_unfinished("interrupted");
  return true;
}

std::vector<TaskResult> run_local(const Plan& plan, const fs::path& exe, int jobs, const Events& events) {
  InterruptGuard guard;
  Scheduler sched(plan, events);
  ChildSet kids;
  while (!sched.done()) {
    if (stop_if_interrupted(kids, sched)) break;
    bool busy = false;
    while (kids.size() < static_cast<std::size_t>(jobs)) {
      const auto t = sched.next();
      if (!t) break;
      try {
        kids.start(exe, plan.tasks[*t], *t);
        if (events.started) events.started(*t, 0);
      } catch (const std::exception& e) {
        sched.finish(*t, {false, e.what(), 0, 0});
      }
      busy = true;
    }
    if (auto r = kids.reap()) {
      sched.finish(r->first, r->second);
      continue;
    }
    if (!busy && kids.size() == 0 && !sched.done())
      throw std::logic_error("sweep scheduler: tasks left that can never start");
    sched.report_progress();
    if (!busy) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return sched.results();
}

Plan only_cases(const Plan& plan, const std::vector<std::string>& patterns) {
  auto wanted = [&](const std::string& name) {
    return std::any_of(patterns.begin(), patterns.end(),
                       [&](const std::string& p) { return ::fnmatch(p.c_str(), name.c_str(), 0) == 0; });
  };
  std::vector<bool> keep(plan.tasks.size(), false);
  for (std::size_t t = 0; t < plan.tasks.size(); ++t) {
    const Task& task = plan.tasks[t];
    if (task.kind != Task::Kind::case_run || !wanted(task.name)) continue;
    for (int k = static_cast<int>(t); k >= 0 && !keep[static_cast<std::size_t>(k)];
         k = plan.tasks[static_cast<std::size_t>(k)].depends_on)
      keep[static_cast<std::size_t>(k)] = true;  // with what it waits for: its start, their packing
  }
  Plan out = plan;
  out.tasks.clear();
  std::erase_if(out.blocked, [&](const auto& b) {
    return std::none_of(plan.tasks.begin(), plan.tasks.end(), [&](const Task& t) {
      return keep[static_cast<std::size_t>(&t - plan.tasks.data())] && t.name == b.first;
    });
  });
  std::vector<int> index(plan.tasks.size(), -1);
  for (std::size_t t = 0; t < plan.tasks.size(); ++t) {
    if (!keep[t]) continue;
    index[t] = static_cast<int>(out.tasks.size());
    out.tasks.push_back(plan.tasks[t]);
  }
  for (Task& task : out.tasks)
    if (task.depends_on >= 0) task.depends_on = index[static_cast<std::size_t>(task.depends_on)];
  const bool any_case = std::any_of(out.tasks.begin(), out.tasks.end(),
                                    [](const Task& t) { return t.kind == Task::Kind::case_run; });
  if (!any_case) {
    std::string list;
    for (const auto& p : patterns) list += (list.empty() ? "" : ", ") + p;
    throw io::CaseError("--only " + list + ": no case left to run matches (finished cases are kept and not rerun)");
  }
  return out;
}

}  // namespace centridem::sweep
