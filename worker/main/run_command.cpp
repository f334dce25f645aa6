// `sprout-worker run JOB --out RESULT`: one job locally, with no network.
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <memory>

#include <spdlog/spdlog.h>

#include "cli_support.hpp"
#include "commands.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/runner/runner.hpp"
#include "sprout/util/build_info.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

namespace sprout::worker {
namespace {

struct RunOptions {
  std::string job_path;             // the job spec (JSON)
  std::string out_path;             // where the result goes (JSON)
  bool quiet = false;               // no progress lines
  std::string checkpoint_dir;       // where checkpoints go (one file per job, replaced each time)
  int checkpoint_every = 0;         // learning episodes between checkpoints; 0: none
  double checkpoint_every_s = 0.0;  // seconds between checkpoints; 0: none
  bool checkpoint_at_end = false;   // also after the last episode, to continue the run to a larger budget
  std::string resume_path;          // a checkpoint to continue from
};

// One progress line on stderr: rewritten in place on a terminal, every 10 % otherwise.
void show_progress(const runner::Progress& p, bool tty) {
  const bool milestone = p.total < 10 || p.episode % (p.total / 10) == 0 || p.episode == p.total;
  if (!tty && !milestone) return;
  const double eta = p.episode > 0 ? p.elapsed_s / p.episode * (p.total - p.episode) : 0.0;
  std::fprintf(stderr, "%sepisode %d/%d  stage %d  train %.4g  test %.4g  best(disc) %.4g  %.1fs  eta %.0fs%s",
               tty ? "\r" : "", p.episode, p.total, p.stage, p.train_return, p.test_return, p.best_test_discounted,
               p.elapsed_s, eta, tty ? "   " : "\n");
  if (tty && p.episode == p.total) std::fputc('\n', stderr);
}

// The curve in ten rows: mean train and test return per tenth of the run and the best test return so far.
void print_curve_summary(const protocol::JobResult& r) {
  const std::size_t n = r.learning.size();
  if (n == 0) return;
  std::printf("transfers:");
  for (const auto& t : r.transfers) std::printf(" stage %d at episode %d;", t.stage, t.episode);
  std::printf("%s\n", r.transfers.empty() ? " none" : "");
  std::printf("%13s %13s %12s %18s\n", "episodes", "train return", "test return", "best test (disc.)");
  const std::size_t step = std::max<std::size_t>(1, n / 10);
  double best = -1e300;
  std::size_t test_index = 0;
  for (std::size_t start = 0; start < n; start += step) {
    const std::size_t end = std::min(n, start + step);
    double train = 0, test = 0;
    int tests = 0;
    for (std::size_t i = start; i < end; ++i) train += r.learning[i].return_;
    for (; test_index < r.tests.size() && static_cast<std::size_t>(r.tests[test_index].episode) < end; ++test_index) {
      test += r.tests[test_index].return_;
      best = std::max(best, r.tests[test_index].discounted_return);
      ++tests;
    }
    std::printf("%6zu-%-6zu %13.3f %12.3f %18.3f\n", start, end - 1, train / double(end - start),
                tests ? test / tests : 0.0, best);
  }
}

int run_job_command(const RunOptions& o) {
  if (!o.checkpoint_dir.empty() && o.checkpoint_every == 0 && o.checkpoint_every_s == 0.0 && !o.checkpoint_at_end)
    throw util::InputError("--checkpoint-dir needs an interval",
                           {"", "", "", "--checkpoint-every, --checkpoint-every-s or --checkpoint-at-end"});
  const protocol::JobSpec spec = protocol::load_job_spec(o.job_path);
  util::check_output_file(o.out_path);  // before the job, not after it
  spdlog::info("job {} ({} episodes) on {}", protocol::job_id(spec), spec.budget.learning_episodes, util::build_id());
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  runner::RunOptions options;
  if (!o.quiet) options.on_progress = [tty](const runner::Progress& p) { show_progress(p, tty); };
  options.checkpoint_dir = o.checkpoint_dir;
  options.checkpoint_every = o.checkpoint_every;
  options.checkpoint_every_s = o.checkpoint_every_s;
  options.checkpoint_at_end = o.checkpoint_at_end;
  options.resume_from = o.resume_path;
  if (!o.resume_path.empty()) spdlog::info("resuming from {}", o.resume_path);
  const protocol::JobResult result = runner::run_job(spec, options);
  util::write_file_atomically(o.out_path, protocol::to_json(result).dump() + "\n");
  const bool diverged = result.status == protocol::JobStatus::diverged;
  double best = -1e300;
  for (const auto& t : result.tests) best = std::max(best, t.return_);
  std::fprintf(stdout, "%s: %zu learning episodes, %zu transfers, best test return %.4f, %.1f s -> %s\n",
               diverged ? ("diverged at episode " + std::to_string(*result.diverged_episode) + " (" +
                           result.diverged_reason + ")").c_str()
                        : "completed",
               result.learning.size(), result.transfers.size(), result.tests.empty() ? 0.0 : best,
               result.wall_time_s, o.out_path.c_str());
  if (!o.quiet) print_curve_summary(result);
  return 0;
}

}  // namespace

void add_run_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<RunOptions>();
  auto* run = app.add_subcommand("run", "run one job locally from a JSON job spec, with no network");
  run->add_option("JOB", o->job_path, "the job spec (JSON)")->required();
  run->add_option("--out,-o", o->out_path, "where to write the result (JSON)")->required();
  run->add_flag("--quiet,-q", o->quiet, "no progress lines");
  auto* dir = run->add_option("--checkpoint-dir", o->checkpoint_dir,
                              "write the job's whole state to DIR/JOB_ID.state (replaced each time), to resume from")
                  ->check(CLI::ExistingDirectory);
  run->add_option("--checkpoint-every", o->checkpoint_every, "learning episodes between checkpoints")
      ->check(CLI::PositiveNumber)
      ->needs(dir);
  run->add_option("--checkpoint-every-s", o->checkpoint_every_s, "seconds between checkpoints (at the next episode end)")
      ->check(CLI::PositiveNumber)
      ->needs(dir);
  run->add_flag("--checkpoint-at-end", o->checkpoint_at_end,
                "also checkpoint after the last episode, so that a job of the same run with a larger budget can "
                "continue from it (--resume)")
      ->needs(dir);
  run->add_option("--resume", o->resume_path,
                  "continue the job from a checkpoint of it, or of a job of its run with another budget that stopped "
                  "within this one (same build): the result is the uninterrupted one's")
      ->check(CLI::ExistingFile);
  run->callback([o, &action] { action = [o] { return run_job_command(*o); }; });
}

}  // namespace sprout::worker
