#pragma once
// One job in its own process (Debian's ODE keeps collision data global, and a crash or an ODE error must cost
// one job, not the worker). The child runs the job and writes JSON lines to a pipe: {"progress":{...}} after
// every learning episode (with "checkpoint": {"episode","path","bytes"} after one that wrote a checkpoint), then
// {"result":{...}} or {"error":{"class":...,"message":...}}.
#include <sys/types.h>

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sprout::worker {

// Where and how often a job saves its state, and where an earlier run of it may have saved one.
struct CheckpointOptions {
  std::string dir;                       // empty: no checkpoints
  int every = 0;                         // learning episodes between checkpoints (0: not by count)
  double every_s = 0.0;                  // seconds between checkpoints (0: not by time)
  std::vector<std::string> resume_from;  // checkpoints that may be of this job: the first that loads is continued
  bool at_end = false;                   // also after the last episode (a search's job: the next rung continues it)
};

class JobProcess {
 public:
  // Forks the child running `spec` (a job spec object). The child dies with the parent (PR_SET_PDEATHSIG).
  JobProcess(std::string job_id, std::string lease_id, const nlohmann::json& spec,
             const CheckpointOptions& checkpoints = {});
  ~JobProcess();
  JobProcess(const JobProcess&) = delete;
  JobProcess& operator=(const JobProcess&) = delete;

  const std::string& job_id() const { return job_id_; }
  const std::string& lease_id() const { return lease_id_; }
  // The coordinator leased the running job again (its earlier lease expired): the run goes on under the new one.
  void renew_lease(std::string lease_id) { lease_id_ = std::move(lease_id); }
  // The read end of the pipe, for poll().
  int fd() const { return fd_; }
  // Reads what the child wrote so far (non-blocking).
  void read_available();
  // True once the child has exited and its pipe is drained; then outcome() is final.
  bool finished();
  // The last progress object (empty before the first episode).
  const nlohmann::json& progress() const { return progress_; }
  // The last checkpoint the child wrote, {"episode","path","bytes"}, or null.
  const nlohmann::json& checkpoint() const { return checkpoint_; }
  // After finished(): {"result": ...} or {"error": {...}}; a child that died without either gives an error of
  // class "crash" (exit status) or "signal" (signal number).
  nlohmann::json outcome() const;
  // Kills the child (SIGKILL) and reaps it.
  void kill();

 private:
  void handle_line(const std::string& line);
  std::string job_id_, lease_id_;
  pid_t pid_ = -1;
  int fd_ = -1;
  bool exited_ = false, eof_ = false;
  int wait_status_ = 0;
  std::string buffer_;
  nlohmann::json progress_ = nlohmann::json::object();
  nlohmann::json checkpoint_;
  std::optional<nlohmann::json> final_;
};

}  // namespace sprout::worker
