#include "sprout/report/gait.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <thread>

#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/store/store_read_jobs.hpp"
#include "sprout/store/store_read_result.hpp"
#include "sprout/util/files.hpp"

extern char** environ;

namespace sprout::report {
namespace fs = std::filesystem;

std::string gait_policy(const std::string& text, const std::string& flag) {
  if (text == "best") return "best";
  if (text == "final" || text == "last") return "final";
  throw GaitError(GaitProblem::bad_parameter, "unknown policy", {"", flag, text, "best, or final (also called last)"});
}

StoredGait::StoredGait(store::Store& store, const std::string& job, const std::string& policy, const GaitFlags& flags)
    : policy_(gait_policy(policy, flags.policy)) {
  if (!protocol::is_id_prefix(job, 6)) throw GaitError(GaitProblem::bad_parameter, "not a job id", {"", flags.job, job, "6 to 32 hex digits"});
  const std::vector<std::string> ids = store::job_ids_with_prefix(store, job);
  if (ids.empty())
    throw GaitError(GaitProblem::unknown_job, "no such job in the database",
                    {"", flags.job, job, "a job id of the database"});
  if (ids.size() > 1)
    throw GaitError(GaitProblem::bad_parameter, "more than one job has this prefix",
                    {"", flags.job, job, "a longer prefix"});
  job_id_ = ids[0];
  const auto stored = store::stored_result(store, job_id_);
  if (!stored) {
    const auto detail = store::job_detail(store, job_id_);
    const std::string state = detail ? detail->state : "unknown";
    throw GaitError(GaitProblem::no_result, "the job has no result yet (it is " + state + ")",
                    {"", flags.job, job_id_, "a job with a stored result (done or diverged)"});
  }
  const protocol::ActorSnapshot& actor = policy_ == "best" ? stored->result.best_actor : stored->result.final_actor;
  if (!(policy_ == "best" ? stored->has_best : stored->has_final) || actor.parameters.empty())
    throw GaitError(GaitProblem::no_actor, "the job's result has no " + policy_ + " actor stored",
                    {"", flags.policy, policy_, "a policy whose actor the result kept"});
  dir_ = std::make_unique<util::PrivateTempDir>("sprout-gait");
  util::write_file_atomically(result_path(), protocol::to_json(stored->result).dump(), /*owner_only=*/true);
}

StoredGait::~StoredGait() = default;

std::vector<std::string> StoredGait::render_args(const std::vector<std::string>& extra) const {
  std::vector<std::string> args = {"env", "render", "--result", result_path(), "--policy", policy_};
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

std::string worker_executable() {
  if (const char* env = std::getenv("SPROUT_WORKER")) return env;
  const fs::path self = fs::read_symlink("/proc/self/exe").parent_path();
  for (const fs::path& candidate : {self / "sprout-worker", self.parent_path() / "worker" / "sprout-worker"})
    if (fs::exists(candidate)) return candidate.string();
  return "sprout-worker";  // from PATH
}

namespace {
volatile sig_atomic_t g_child = 0;
extern "C" void forward_signal(int sig) {
  if (g_child > 0) ::kill(static_cast<pid_t>(g_child), sig);
}
}  // namespace

WorkerRun run_worker(const std::string& worker, const std::vector<std::string>& args,
                     const std::optional<std::string>& capture_in, std::optional<std::chrono::milliseconds> timeout) {
  std::vector<std::string> all = {worker};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const std::string output = capture_in ? *capture_in + "/output.txt" : "";
  if (capture_in) {
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, output.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  }
  WorkerRun run;
  pid_t pid = -1;
  const int rc = worker.find('/') == std::string::npos
                     ? ::posix_spawnp(&pid, worker.c_str(), &actions, nullptr, argv.data(), environ)
                     : ::posix_spawn(&pid, worker.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    throw util::Error(std::string("cannot run sprout-worker: ") + std::strerror(rc),
                      {worker, "", "", "the sprout-worker executable (set SPROUT_WORKER)"});
  int status = 0;
  if (capture_in) {
    const auto deadline = std::chrono::steady_clock::now() + timeout.value_or(std::chrono::hours(24 * 365));
    while (::waitpid(pid, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() >= deadline) {
        run.timed_out = true;
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    run.output = util::read_text_file(output, "sprout-worker's output");
  } else {
    // The worker gets the signals meant for the command, and this process lives on to remove its files.
    g_child = pid;
    struct sigaction forward {}, old_int {}, old_term {}, old_hup {};
    forward.sa_handler = forward_signal;
    sigemptyset(&forward.sa_mask);
    ::sigaction(SIGINT, &forward, &old_int);
    ::sigaction(SIGTERM, &forward, &old_term);
    ::sigaction(SIGHUP, &forward, &old_hup);
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    ::sigaction(SIGINT, &old_int, nullptr);
    ::sigaction(SIGTERM, &old_term, nullptr);
    ::sigaction(SIGHUP, &old_hup, nullptr);
    g_child = 0;
  }
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return run;
}

}  // namespace sprout::report
