// sprout: the coordinator and the user's command line.
#include <CLI/CLI.hpp>

int main(int argc, char** argv) {
  CLI::App app{"sprout: grid sweeps of developmental RL jobs"};
  app.require_subcommand(1);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
