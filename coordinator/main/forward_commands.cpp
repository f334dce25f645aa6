// `sprout env ...` and `sprout eval ...` run `sprout-worker env ...` / `sprout-worker eval ...`, the way git runs
// its subcommands: `sprout` itself links no ODE, Eigen, nn, agents or envs.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <vector>

#include "commands.hpp"
#include "sprout/util/error.hpp"

namespace sprout::cli {

std::string find_worker_executable() {
  if (const char* env = std::getenv("SPROUT_WORKER")) return env;
  namespace fs = std::filesystem;
  const fs::path self = fs::read_symlink("/proc/self/exe").parent_path();
  for (const fs::path& candidate : {self / "sprout-worker", self.parent_path() / "worker" / "sprout-worker"})
    if (fs::exists(candidate)) return candidate.string();
  return "sprout-worker";  // from PATH
}

void register_forward_commands(CLI::App& app, Action& action) {
  for (const char* name : {"env", "eval"}) {
    auto* cmd = app.add_subcommand(name, std::string("same as `sprout-worker ") + name + " ...` (forwarded)");
    cmd->prefix_command();
    cmd->set_help_flag();  // --help goes to sprout-worker too
    const std::string sub = name;
    cmd->callback([&action, cmd, sub] {
      auto args = std::make_shared<std::vector<std::string>>(cmd->remaining());
      action = [args, sub]() -> int {
        const std::string exe = find_worker_executable();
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
