#pragma once
// A stored job's gait: its saved actor's rollout, drawn by `sprout-worker env render --result FILE --policy P`
// (sprout links no physics). `sprout env render --db DB --job ID` and the dashboard's /api/job/gait.svg both read
// the result from the store (store_read_result.hpp), write it to a private temp directory removed however they end,
// and run the worker on it.
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sprout/store/store.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

namespace sprout::report {

// Why a stored job cannot be drawn: the dashboard answers 400 for a bad parameter, 404 for the rest.
enum class GaitProblem { bad_parameter, unknown_job, no_result, no_actor };

class GaitError : public util::InputError {
 public:
  GaitError(GaitProblem problem, const std::string& message, util::ErrorContext context)
      : util::InputError(message, std::move(context)), problem_(problem) {}
  GaitProblem problem() const { return problem_; }

 private:
  GaitProblem problem_;
};

// The policy's one name, "best" or "final" (the worker's, the store's actors.which); "last" is final's other name.
// Throws GaitError (bad_parameter) naming `flag` for anything else.
std::string gait_policy(const std::string& text, const std::string& flag);

// The names the errors give the job and the policy: the CLI's flags or the API's parameters.
struct GaitFlags {
  std::string job = "--job", policy = "--policy";
};

// The stored result of job `job` (6 to 32 hex digits: a unique prefix of its id) with its spec and actors, as
// result JSON in a fresh private temp directory, which the destructor removes with whatever else was written there
// (the SVG and PNG). Throws GaitError for a bad id, an unknown job, a job without a result, a result without the
// `policy` ("best" | "final") actor.
class StoredGait {
 public:
  StoredGait(store::Store& store, const std::string& job, const std::string& policy, const GaitFlags& flags = {});
  ~StoredGait();
  StoredGait(const StoredGait&) = delete;
  StoredGait& operator=(const StoredGait&) = delete;

  const std::string& job_id() const { return job_id_; }
  const std::string& dir() const { return dir_->path(); }
  std::string result_path() const { return dir() + "/result.json"; }
  // `env render --result FILE --policy P` and `extra` (the rest of the worker's flags: --out, --steps ...).
  std::vector<std::string> render_args(const std::vector<std::string>& extra) const;

 private:
  std::string job_id_, policy_;
  std::unique_ptr<util::PrivateTempDir> dir_;
};

// sprout-worker: $SPROUT_WORKER, next to this executable (install), in the build tree's worker/, or from PATH.
std::string worker_executable();

struct WorkerRun {
  int exit_code = -1;  // 128 + signal when it was killed
  bool timed_out = false;
  std::string output;  // its stdout and stderr, when captured
};
// Runs `worker` with `args` (without argv[0]) and waits for it. With `capture_in` (a directory) its output goes to a
// file there and is returned, stdin is /dev/null, and after `timeout` it is killed. Otherwise it shares the
// terminal, and SIGINT, SIGTERM and SIGHUP reach it (and not this process) until it ends.
WorkerRun run_worker(const std::string& worker, const std::vector<std::string>& args,
                     const std::optional<std::string>& capture_in = std::nullopt,
                     std::optional<std::chrono::milliseconds> timeout = std::nullopt);

}  // namespace sprout::report
