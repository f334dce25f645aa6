// sprout-worker: serves a coordinator (`connect`), runs jobs (`run`), shows and plays envs (`env list|info|rollout|render`) and replays saved
// actors (`eval`). Exit codes: 0 success, 1 a failed job or command, 2 invalid input (the message names what,
// where and what was expected).
#include <cstdio>

#include <CLI/CLI.hpp>

#include "commands.hpp"
#include "sprout/util/build_info.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/log.hpp"

int main(int argc, char** argv) {
  CLI::App app{"sprout-worker: runs Sprout jobs (simulation and training)"};
  app.require_subcommand(1);
  std::string log_level = "warn";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off");
  app.set_version_flag("--version", sprout::util::build_id());

  sprout::worker::Action action;
  sprout::worker::add_run_command(app, action);
  sprout::worker::add_env_commands(app, action);
  sprout::worker::add_eval_command(app, action);
  sprout::worker::add_connect_command(app, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;  // --help and --version exit 0; a bad command line is invalid input
  }
  try {
    sprout::util::setup_logging(log_level);
    if (action) return action();
  } catch (const sprout::util::InputError& e) {
    std::fprintf(stderr, "sprout-worker: invalid input: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sprout-worker: failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
