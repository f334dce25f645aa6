#include "sprout/client/job_process.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

#include <spdlog/spdlog.h>

#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/json_text.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/runner/runner.hpp"
#include "sprout/util/error.hpp"

namespace sprout::worker {
namespace {

void write_all(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) _exit(3);  // the worker is gone
    done += static_cast<std::size_t>(n);
  }
}

// PROTOCOL.md 3.3: a return is a number or null (no test this episode, or not finite); 0 would draw as a point.
nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

std::int64_t file_size(const std::string& path) {
  std::error_code error;
  const auto size = std::filesystem::file_size(path, error);
  return error ? 0 : static_cast<std::int64_t>(size);
}

[[noreturn]] void run_child(int fd, const nlohmann::json& spec_json, const CheckpointOptions& checkpoints) {
  nlohmann::json out;
  try {
    const protocol::JobSpec spec = protocol::parse_job_spec(spec_json, "lease");
    runner::RunOptions options;
    options.on_progress = [fd](const runner::Progress& p) {
      nlohmann::json line = {{"progress",
                              {{"episode", p.episode}, {"total", p.total}, {"stage", p.stage},
                               {"train_return", finite_or_null(p.train_return)},
                               {"test_return", finite_or_null(p.test_return)}}}};
      if (!p.checkpoint.empty())
        line["checkpoint"] = {{"episode", p.episode}, {"path", p.checkpoint}, {"bytes", file_size(p.checkpoint)}};
      write_all(fd, line.dump() + "\n");
    };
    options.checkpoint_dir = checkpoints.dir;
    options.checkpoint_every = checkpoints.every;
    options.checkpoint_every_s = checkpoints.every_s;
    options.checkpoint_at_end = checkpoints.at_end;
    options.resume_candidates = checkpoints.resume_from;
    options.on_resume_skipped = [](const std::string& path, const std::string& why) {
      spdlog::warn("not resuming from {}: {}", path, why);
    };
    out = {{"result", protocol::to_json(runner::run_job(spec, options))}};
  } catch (const util::InputError& e) {
    out = {{"error", {{"class", "input"}, {"message", e.what()}}}};
  } catch (const std::exception& e) {
    out = {{"error", {{"class", "runtime"}, {"message", e.what()}}}};
  }
  write_all(fd, out.dump() + "\n");
  ::close(fd);
  _exit(0);
}

}  // namespace

JobProcess::JobProcess(std::string job_id, std::string lease_id, const nlohmann::json& spec,
                       const CheckpointOptions& checkpoints)
    : job_id_(std::move(job_id)), lease_id_(std::move(lease_id)) {
  int fds[2];
  if (::pipe(fds) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  const pid_t parent = ::getpid();
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid_ == 0) {
    ::close(fds[0]);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) _exit(4);
    // SIGTERM and Ctrl-C reach the whole process group (scancel, Slurm preemption, a terminal): the worker decides
    // what happens to its jobs (hand-back) and ends runners with SIGKILL; a runner that died of the signal first
    // would be reported FAILED and charged an attempt.
    ::signal(SIGTERM, SIG_IGN);
    ::signal(SIGINT, SIG_IGN);
    ::signal(SIGUSR1, SIG_IGN);
    run_child(fds[1], spec, checkpoints);
  }
  ::close(fds[1]);
  fd_ = fds[0];
  ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK);
}

JobProcess::~JobProcess() {
  if (!exited_) kill();
  if (fd_ >= 0) ::close(fd_);
}

void JobProcess::read_available() {
  if (eof_) return;
  char chunk[65536];
  for (;;) {
    const ssize_t n = ::read(fd_, chunk, sizeof chunk);
    if (n > 0) {
      buffer_.append(chunk, static_cast<std::size_t>(n));
      continue;
    }
    if (n == 0) eof_ = true;
    if (n < 0 && errno == EINTR) continue;
    break;
  }
  std::size_t start = 0, newline;
  while ((newline = buffer_.find('\n', start)) != std::string::npos) {
    handle_line(buffer_.substr(start, newline - start));
    start = newline + 1;
  }
  buffer_.erase(0, start);
}

void JobProcess::handle_line(const std::string& line) {
  nlohmann::json j;
  try {
    j = protocol::parse_json(line, {"the runner of job " + job_id_});
  } catch (const util::InputError&) {
    return;  // not a line of ours: the outcome says the runner ended without a result
  }
  if (!j.is_object()) return;
  if (j.contains("progress")) progress_ = j["progress"];
  if (j.contains("checkpoint")) checkpoint_ = j["checkpoint"];
  else if (j.contains("result") || j.contains("error")) final_ = std::move(j);
}

bool JobProcess::finished() {
  read_available();
  if (!exited_) {
    const pid_t r = ::waitpid(pid_, &wait_status_, WNOHANG);
    if (r == pid_) exited_ = true;
  }
  if (exited_ && !eof_) read_available();
  return exited_ && eof_;
}

nlohmann::json JobProcess::outcome() const {
  if (final_) return *final_;
  if (WIFSIGNALED(wait_status_))
    return {{"error", {{"class", "signal"}, {"message", "runner process killed by signal " + std::to_string(WTERMSIG(wait_status_))}}}};
  return {{"error", {{"class", "crash"}, {"message", "runner process exited with status " +
                                                         std::to_string(WIFEXITED(wait_status_) ? WEXITSTATUS(wait_status_) : -1) +
                                                         " without a result"}}}};
}

void JobProcess::kill() {
  if (exited_ || pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  ::waitpid(pid_, &wait_status_, 0);
  exited_ = true;
  eof_ = true;
}

}  // namespace sprout::worker
