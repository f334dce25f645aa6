// `sprout env ...` and `sprout eval ...` run `sprout-worker env ...` / `sprout-worker eval ...`, the way git runs
// its subcommands: `sprout` itself links no ODE, Eigen, nn, agents or envs. `sprout env render --db DB --job ID`
// is the one exception it reads first: the job's stored result goes to the worker as a temp file (report/gait.hpp).
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include "commands.hpp"
#include "query_common.hpp"
#include "sprout/report/gait.hpp"
#include "sprout/util/error.hpp"

namespace sprout::cli {

namespace {

bool names_db(const std::vector<std::string>& args) {
  return std::any_of(args.begin(), args.end(),
                     [](const std::string& a) { return a == "--db" || a.rfind("--db=", 0) == 0; });
}

// `env render --db DB --job ID [--policy best|final|last] [the worker's other render flags]`.
int render_stored_job(const std::vector<std::string>& args) {
  CLI::App app{"sprout env render --db DB --job ID: draw a stored job's gait"};
  app.allow_extras();
  std::string db, job, policy = "best";
  app.add_option("--db", db)->required();
  app.add_option("--job", job)->required();
  app.add_option("--policy", policy);
  std::vector<std::string> reversed(args.rbegin(), args.rend() - 1);  // without "render"; CLI11 parses from the back
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw util::InputError("bad env render --db command line",
                           {"", "", e.what(), "--db DB --job ID [--policy best|final]"});
  }
  for (const std::string& extra : app.remaining())
    for (const char* owned : {"--result", "--env", "--actions", "--param", "-p"})
      if (extra == owned || extra.rfind(std::string(owned) + "=", 0) == 0)
        throw util::InputError("render --db draws the stored job's actor",
                               {"", owned, extra, "no " + std::string(owned) + " with --db"});
  auto store = open_for_query(db);
  const report::StoredGait gait(store, job, policy);
  return report::run_worker(report::worker_executable(), gait.render_args(app.remaining())).exit_code;
}

}  // namespace

void register_forward_commands(CLI::App& app, Action& action) {
  for (const char* name : {"env", "eval"}) {
    auto* cmd = app.add_subcommand(name, std::string("same as `sprout-worker ") + name + " ...` (forwarded)");
    cmd->prefix_command();
    cmd->set_help_flag();  // --help goes to sprout-worker too
    const std::string sub = name;
    cmd->callback([&action, cmd, sub] {
      auto args = std::make_shared<std::vector<std::string>>(cmd->remaining());
      action = [args, sub]() -> int {
        if (sub == "env" && !args->empty() && args->front() == "render" && names_db(*args))
          return render_stored_job(*args);
        const std::string exe = report::worker_executable();
        std::vector<std::string> all = {exe, sub};
        all.insert(all.end(), args->begin(), args->end());
        std::vector<char*> argv;
        for (auto& a : all) argv.push_back(a.data());
        argv.push_back(nullptr);
        ::execvp(exe.c_str(), argv.data());
        throw util::Error(std::string("cannot run sprout-worker: ") + std::strerror(errno),
                          {exe, "", "", "the sprout-worker executable (set SPROUT_WORKER)"});
      };
    });
  }
}

}  // namespace sprout::cli
