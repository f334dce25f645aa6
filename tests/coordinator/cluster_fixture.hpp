#pragma once
// Real processes for the distributed tests: `sprout serve` on a loopback port, `sprout-worker connect`
// workers, a real SQLite file, all in a temp dir. Signals are sent for real (SIGKILL, SIGTERM).
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/store/store.hpp"

extern char** environ;

namespace sprout::cluster_test {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A background process with its output in a log file.
class Process {
 public:
  Process(const std::vector<std::string>& args, const std::string& log) : log_(log) {
    std::vector<std::string> copy = args;
    std::vector<char*> argv;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t parent = ::getpid();
    pid_ = ::fork();
    if (pid_ == 0) {  // only async-signal-safe calls until exec
      // Killed with the test, even when the test itself is killed (SIGKILL, a closed pipe) and no destructor runs.
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(127);
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
      if (fd >= 0) {
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
      }
      ::execve(argv[0], argv.data(), environ);
      ::_exit(127);
    }
  }
  ~Process() { kill(SIGKILL); }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  void kill(int sig) {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, sig);
      if (sig == SIGKILL) wait_exit(5s);
    }
  }
  // Waits for the exit; returns the exit code (or 128 + signal), -1 on timeout.
  int wait_exit(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (!exited_) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        exited_ = true;
        code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        break;
      }
      if (std::chrono::steady_clock::now() > deadline) return -1;
      std::this_thread::sleep_for(20ms);
    }
    return code_;
  }
  std::string log() const { return slurp(log_); }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  std::string log_;
  bool exited_ = false;
  int code_ = -1;
};

// Polls `condition` until true or the timeout; returns the final value. A condition that throws (a database
// another process is still creating or migrating) counts as false until then.
inline bool eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  const auto holds = [&] {
    try {
      return condition();
    } catch (const std::exception&) {
      if (std::chrono::steady_clock::now() > deadline) throw;
      return false;
    }
  };
  for (;;) {
    if (holds()) return true;
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(50ms);
  }
}

// A temp dir with a database, a coordinator and workers.
class Cluster {
 public:
  Cluster() {
    std::string pattern = (fs::temp_directory_path() / "sprout-cluster-XXXXXX").string();
    dir_ = ::mkdtemp(pattern.data());
    db_ = (fs::path(dir_) / "sweep.db").string();
  }
  ~Cluster() {
    workers_.clear();
    coordinator_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  const std::string& db() const { return db_; }
  std::string file(const std::string& name) const { return (fs::path(dir_) / name).string(); }
  const std::string& endpoint() const { return endpoint_; }

  // Starts `sprout serve` (on `port`, or an OS-chosen one) and waits until it serves.
  // Heartbeats every 200 ms, liveness 5; leases of `lease_s`.
  void start_coordinator(const std::vector<std::string>& extra = {}, const std::string& port = "*", int lease_s = 3) {
    std::vector<std::string> args = {SPROUT_CLI_EXE, "serve", "--db", db_, "--bind", "tcp://127.0.0.1:" + port,
                                     "--heartbeat-ms", "200", "--liveness", "5", "--lease-s", std::to_string(lease_s)};
    args.insert(args.end(), extra.begin(), extra.end());
    const std::string log = file("coordinator-" + std::to_string(++coordinator_runs_) + ".log");
    coordinator_ = std::make_unique<Process>(args, log);
    const std::regex served("serving .* on (tcp://127\\.0\\.0\\.1:[0-9]+)");
    std::smatch m;
    std::string text;
    eventually([&] { text = slurp(log); return std::regex_search(text, m, served); }, 10s);
    if (!m.empty()) endpoint_ = m[1].str();
  }
  Process& coordinator() { return *coordinator_; }
  void stop_coordinator_hard() { coordinator_->kill(SIGKILL); }

  Process& start_worker(const std::string& id, int slots = 1, const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = {SPROUT_WORKER_EXE, "--log-level", "info", "connect", endpoint_, "--slots",
                                     std::to_string(slots), "--id", id};
    args.insert(args.end(), extra.begin(), extra.end());
    workers_.push_back(std::make_unique<Process>(args, file("worker-" + id + ".log")));
    return *workers_.back();
  }

  // Writes a sweep file and submits it straight into the database.
  void submit(const nlohmann::json& sweep) {
    const std::string path = file(sweep["name"].get<std::string>() + ".json");
    std::ofstream(path) << sweep.dump(2);
    Process submit({SPROUT_CLI_EXE, "submit", path, "--db", db_}, file("submit.log"));
    submit.wait_exit(30s);
  }

  // One read-only look at the database.
  std::int64_t count(const std::string& sql) const {
    auto store = store::Store::open_read_only(db_);
    auto q = store.database().query(sql);
    return q->step() ? q->column_int(0) : -1;
  }
  bool finished(const std::string& sweep) const {
    auto store = store::Store::open_read_only(db_);
    const auto p = store.progress(sweep);
    return p && p->pending == 0 && p->leased == 0;
  }

 private:
  std::string dir_, db_, endpoint_;
  std::unique_ptr<Process> coordinator_;
  std::vector<std::unique_ptr<Process>> workers_;
  int coordinator_runs_ = 0;
};

// A sweep of `jobs` dummy jobs (seeds 0..jobs-1), each sleeping `sleep_ms` per learning episode.
inline nlohmann::json dummy_sweep(const std::string& name, int jobs, int sleep_ms, int episodes = 5) {
  return {{"name", name},
          {"base", {{"env", {{"name", "dummy"}}},
                    {"algorithm", {{"name", "dummy"}, {"params", {{"sleep_ms", sleep_ms}}}}},
                    {"budget", {{"learning_episodes", episodes}, {"test_episodes", 1}}}}},
          {"seeds", jobs},
          {"grid", nlohmann::json::array({{{"name", "all"}}})}};
}

}  // namespace sprout::cluster_test
