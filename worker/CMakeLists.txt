add_subdirectory(runner)
add_subdirectory(client)
# sprout-worker: run, env (list, info, rollout, render), eval. One file per command, plus shared helpers.
add_executable(sprout-worker
  main/main.cpp
  main/cli_support.cpp
  main/run_command.cpp
  main/env_commands.cpp
  main/rollout.cpp
  main/eval_command.cpp
  main/render_command.cpp
  main/svg_render.cpp
  main/connect_command.cpp)
target_link_libraries(sprout-worker PRIVATE sprout_worker_client sprout_runner sprout_util CLI11::CLI11 nlohmann_json::nlohmann_json)
