#pragma once
// The subcommands of sprout-worker. Each add_* registers its subcommand(s) on `app`; when the command line
// picks one, `action` is set to the function that runs it, which main calls inside its error handling (an
// InputError -> exit code 2, any other exception -> 1). Not thread-safe (one command line per process).
#include <functional>

#include <CLI/CLI.hpp>

namespace sprout::worker {

// Runs the chosen command; returns the process exit code.
using Action = std::function<int()>;

// `run JOB --out RESULT`: one job locally, with no network (run_command.cpp).
void add_run_command(CLI::App& app, Action& action);
// `env list|info|rollout|render` (env_commands.cpp, render_command.cpp).
void add_env_commands(CLI::App& app, Action& action);
// The `render` subcommand of `env` (render_command.cpp).
void add_render_command(CLI::App& env_app, Action& action);
// `eval RESULT`: test episodes of a saved actor (eval_command.cpp).
void add_eval_command(CLI::App& app, Action& action);
void add_connect_command(CLI::App& app, Action& action);

}  // namespace sprout::worker
