// sprout: the coordinator and the user's command line. Subcommands live in their own files (commands.hpp).
#include <CLI/CLI.hpp>

#include <exception>
#include <iostream>

#include "commands.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/log.hpp"

int main(int argc, char** argv) {
  using namespace sprout;
  CLI::App app{"sprout: grid sweeps of developmental RL jobs"};
  app.require_subcommand(1);
  cli::Action action;
  cli::register_sweep_command(app, action);
  cli::register_coordinator_commands(app, action);
  cli::register_run_command(app, action);
  cli::register_query_command(app, action);
  cli::register_figure_command(app, action);
  cli::register_db_command(app, action);
  cli::register_dashboard_command(app, action);
  cli::register_forward_commands(app, action);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? cli::kExitOk : cli::kExitBadInput;  // --help exits 0; a bad command line is bad input
  }
  if (!action) return cli::kExitOk;
  try {
    util::setup_logging("warn");  // warnings on stderr, never in a command's output
    return action();
  } catch (const util::InputError& e) {
    std::cerr << "sprout: " << e.what() << "\n";
    return cli::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "sprout: error: " << e.what() << "\n";
    return cli::kExitFailure;
  }
}
