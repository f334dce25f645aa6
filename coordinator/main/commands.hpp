#pragma once
// The subcommands of `sprout`. Each command file (sweep_command.cpp, ...) defines one register_*_command that
// adds its subcommand to the app; main.cpp calls them all. A command does its work in the action it stores:
// main runs the chosen action after parsing and maps errors to exit codes (exit_codes below), so that every
// command reports a bad input the same way.
#include <atomic>
#include <functional>
#include <string>

#include <CLI/CLI.hpp>

namespace sprout::cli {

// Exit codes of every command.
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;     // anything else went wrong (util::Error, std::exception)
inline constexpr int kExitBadInput = 2;    // util::InputError: a bad file, config value or argument

// What the chosen subcommand does once the command line is parsed: returns the exit code; may throw
// util::InputError (exit 2, the message on stderr) or other exceptions (exit 1).
using Action = std::function<int()>;

// `sprout sweep expand FILE [--json]` (sweep_command.cpp). Sets `action` when the subcommand is chosen.
void register_sweep_command(CLI::App& app, Action& action);
// serve, submit, status, cancel, retry, drain, keygen (coordinator_commands.cpp).
void register_coordinator_commands(CLI::App& app, Action& action);
// run: the embedded coordinator and local workers in one command.
void register_run_command(CLI::App& app, Action& action);
// query: progress, configs, seeds, failures, curve and read-only sql on a database (query_command.cpp).
void register_query_command(CLI::App& app, Action& action);
// figure: median/quartile figures of a sweep, or the paper's panels (figure_command.cpp).
void register_figure_command(CLI::App& app, Action& action);
// db: snapshot, merge and info of database files (db_command.cpp).
void register_db_command(CLI::App& app, Action& action);

// dashboard: the web dashboard of a database without a coordinator (dashboard_command.cpp).
void register_dashboard_command(CLI::App& app, Action& action);

// env and eval, forwarded to sprout-worker.
void register_forward_commands(CLI::App& app, Action& action);

// SIGTERM/SIGINT set the stop flag (serve, run, status --watch).
void install_stop_handlers();
const std::atomic<bool>& stop_flag();

}  // namespace sprout::cli
