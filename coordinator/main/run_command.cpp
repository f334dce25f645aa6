// `sprout run FILE [--db FILE] [--workers N] [--checkpoint-dir DIR]`: the embedded default. Queues the sweep in a local database, serves
// it from an in-process coordinator on a loopback port to N local `sprout-worker connect` processes, shows a
// progress bar, then a summary table. Resumable: run it again after Ctrl-C and only unfinished jobs run.
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <thread>
#include <vector>

#include <spdlog/spdlog.h>

#include "commands.hpp"
#include "dashboard_options.hpp"
#include "sprout/broker/broker.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/report/claims.hpp"
#include "sprout/report/gait.hpp"
#include "sprout/search/search.hpp"
#include "sprout/status/status.hpp"
#include "sprout/store/store_read.hpp"
#include "sprout/util/clock.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"
#include "sprout/util/log.hpp"

extern char** environ;

namespace sprout::cli {
namespace {

namespace fs = std::filesystem;

// Where the local workers keep their checkpoints (`sprout-worker connect --checkpoint-*`); no directory: none.
struct Checkpoints {
  std::string dir;
  int every = 0;
  double every_s = 300.0;
};

pid_t spawn_worker(const std::string& exe, const std::string& endpoint, int index, const Checkpoints& checkpoints) {
  const std::string id = "local-" + std::to_string(::getpid()) + "-" + std::to_string(index);
  std::vector<std::string> args = {exe, "--log-level", "error", "connect", endpoint, "--slots", "1", "--id", id};
  if (!checkpoints.dir.empty())
    args.insert(args.end(), {"--checkpoint-dir", checkpoints.dir, "--checkpoint-every", std::to_string(checkpoints.every),
                             "--checkpoint-every-s", std::to_string(checkpoints.every_s)});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawnp(&pid, exe.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
    throw util::Error("cannot start a worker", {exe, "", "", "the sprout-worker executable (set SPROUT_WORKER)"});
  return pid;
}

// On a terminal the bar is redrawn in place. Otherwise (a log) a line is printed at every tenth of the sweep, and
// at most once a minute between them when jobs finished: a search's total grows as its rungs are added, so its
// tenths can stay the same for a long time.
void draw_progress(const nlohmann::json& s, double elapsed) {
  static const bool tty = ::isatty(STDERR_FILENO) != 0;
  static long long last_tenth = -1, last_finished = -1;
  static double last_line = 0.0;
  const long long total = s["total"], done = s["done"], diverged = s["diverged"], failed = s["failed"],
                  running = s["running"], cancelled = s["cancelled"];
  const long long finished = done + diverged + failed + cancelled;
  const int width = 30;
  const int filled = total > 0 ? static_cast<int>(width * finished / total) : width;
  const double eta = finished > 0 ? elapsed / finished * (total - finished) : 0.0;
  const long long tenth = total > 0 ? 10 * finished / total : 10;
  if (!tty && tenth == last_tenth && (finished == last_finished || elapsed - last_line < 60.0)) return;
  last_tenth = tenth;
  last_finished = finished;
  last_line = elapsed;
  if (tty) std::fputc('\r', stderr);
  std::fprintf(stderr, "[%s%s] %lld/%lld  running %lld  diverged %lld  failed %lld  %.0fs  eta %.0fs   ",
               std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), finished, total, running,
               diverged, failed, elapsed, eta);
  if (!tty) std::fputc('\n', stderr);
}

// Per configuration: medians over its seeds (one fallen seed at -996 does not make the configuration's final test
// -502), and how many of its runs fell at their end or diverged.
void print_summary(store::Store& store, const std::string& sweep) {
  std::printf("\n%-14s %5s %8s %4s %12s %12s %9s %7s  %s\n", "block", "seeds", "diverged", "fell", "best test",
              "final test", "transfers", "s/job", "configuration");
  const std::vector<store::RunOutcome> runs = store::run_outcomes(store, sweep);
  int fell = 0;
  for (std::size_t i = 0; i < runs.size();) {
    std::size_t end = i;
    std::vector<double> best, final, transfers, wall;
    int diverged = 0, fell_here = 0;
    for (; end < runs.size() && runs[end].configuration == runs[i].configuration; ++end) {
      best.push_back(runs[end].best_test_return);
      final.push_back(runs[end].final_test_return);
      transfers.push_back(static_cast<double>(runs[end].transfers));
      wall.push_back(runs[end].wall_time_s);
      diverged += runs[end].diverged;
      fell_here += runs[end].fell;
    }
    fell += fell_here;
    std::printf("%-14s %5zu %8d %4d %12.2f %12.2f %9.1f %7.1f  %s\n", runs[i].block.c_str(), end - i, diverged,
                fell_here, report::quartiles(best).median, report::quartiles(final).median,
                report::quartiles(transfers).median, report::quartiles(wall).median, runs[i].label.c_str());
    i = end;
  }
  std::printf("(best and final test: undiscounted test return, median over seeds; fell: runs whose final test "
              "episode ended in a fall, %d in all; `sprout query best` and `sprout query seeds` give more)\n", fell);
}

}  // namespace

void register_run_command(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("run", "run a whole sweep here: embedded coordinator and local workers");
  auto file = std::make_shared<std::string>(), db = std::make_shared<std::string>();
  auto workers = std::make_shared<int>(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  cmd->add_option("FILE", *file, "the sweep file")->required();
  cmd->add_option("--db", *db, "the database (default: <sweep name>.sprout.db here)");
  cmd->add_option("--workers", *workers, "local worker processes (default: the number of cores)")->check(CLI::Range(1, 1024));
  auto checkpoints = std::make_shared<Checkpoints>();
  auto* dir = cmd->add_option("--checkpoint-dir", checkpoints->dir,
                              "the workers save each job's state there, so an interrupted run continues its jobs "
                              "where they were");
  cmd->add_option("--checkpoint-every", checkpoints->every, "learning episodes between checkpoints (default: by time only)")
      ->check(CLI::NonNegativeNumber)
      ->needs(dir);
  cmd->add_option("--checkpoint-every-s", checkpoints->every_s, "seconds between checkpoints (default 300)")
      ->check(CLI::NonNegativeNumber)
      ->needs(dir);
  auto http = std::make_shared<HttpOptions>();
  add_http_options(cmd, *http);
  cmd->callback([&action, file, db, workers, checkpoints, http] {
    action = [file, db, workers, checkpoints, http] {
      util::setup_logging("warn");
      const auto parsed = sweep::load_sweep_file(*file);
      const std::string path = db->empty() ? parsed.name + ".sprout.db" : *db;
      auto store = store::Store::open(path);
      const auto added = ingest::store_sweep(store, parsed, util::read_text_file(*file, "the sweep file"),
                                             util::unix_now());
      std::printf("sweep %s: %zu jobs (%lld new) in %s\n", parsed.name.c_str(), added.jobs,
                  static_cast<long long>(added.report.new_jobs), path.c_str());
      std::fflush(stdout);
      (void)store.retry_sweep(parsed.name, false, util::unix_now());  // a resumed run re-tries failures too
      install_stop_handlers();
      broker::BrokerOptions options;
      options.endpoint = "tcp://127.0.0.1:*";
      options.heartbeat_ms = 500;
      options.lease_s = 15;
      if (!http->address.empty()) options.board = std::make_shared<status::LiveBoard>();
      broker::Broker broker(store, options);
      const auto dashboard = start_dashboard(path, options.board, *http, /*insecure=*/false);
      const std::string exe = report::worker_executable();
      std::vector<pid_t> pids;
      for (int i = 0; i < *workers; ++i) pids.push_back(spawn_worker(exe, broker.endpoint(), i, *checkpoints));
      const auto start = std::chrono::steady_clock::now();
      auto last_draw = start - std::chrono::seconds(1);
      nlohmann::json s;
      for (;;) {
        broker.step(std::chrono::milliseconds(100));
        if (std::chrono::steady_clock::now() - last_draw < std::chrono::milliseconds(500) && !stop_flag()) continue;
        last_draw = std::chrono::steady_clock::now();
        s = status::sweeps_status(store, parsed.name).at(0);
        draw_progress(s, std::chrono::duration<double>(last_draw - start).count());
        if (stop_flag()) break;
        // Idle: done, unless a search has next rungs to add (the broker decides at most once a second).
        if (s["pending"].get<long long>() + s["running"].get<long long>() == 0 &&
            search::advance_search(store, parsed.name, util::unix_now()) == 0)
          break;
      }
      // Stop the workers: SIGTERM makes them hand back unfinished jobs; keep serving until they have left.
      for (pid_t pid : pids) ::kill(pid, SIGTERM);
      const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(6);
      std::size_t alive = pids.size();
      while (alive > 0 && std::chrono::steady_clock::now() < deadline) {
        broker.step(std::chrono::milliseconds(50));
        alive = 0;
        for (pid_t& pid : pids)
          if (pid > 0 && ::waitpid(pid, nullptr, WNOHANG) == 0) ++alive;
          else pid = -1;
      }
      for (pid_t pid : pids)
        if (pid > 0) ::kill(pid, SIGKILL), ::waitpid(pid, nullptr, 0);
      std::fputc('\n', stderr);
      if (stop_flag()) {
        std::printf("interrupted: run the same command again to finish the remaining jobs\n");
        return 130;
      }
      print_summary(store, parsed.name);
      return s["failed"].get<long long>() > 0 ? kExitFailure : kExitOk;
    };
  });
}

}  // namespace sprout::cli
