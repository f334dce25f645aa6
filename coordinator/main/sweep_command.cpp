// `sprout sweep ...`: sweep files. `expand` validates and expands a sweep file without any database.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "commands.hpp"
#include "sprout/sweep/sweep.hpp"

namespace sprout::cli {
namespace {

// The human summary: jobs per block, plans generated, distinct configurations, total jobs.
void print_summary(const sweep::SweepFile& file, const sweep::Expansion& e) {
  std::printf("sweep %s (%s)%s%s\n", file.name.c_str(), file.source.c_str(), file.description.empty() ? "" : ": ",
              file.description.c_str());
  std::size_t width = 5;
  for (const auto& b : e.blocks) width = std::max(width, b.name.size());
  std::printf("  %-*s %12s %9s %7s %9s %7s\n", static_cast<int>(width), "block", "combinations", "excluded", "jobs",
              "new jobs", "plans");
  for (const auto& b : e.blocks)
    std::printf("  %-*s %12zu %9zu %7zu %9zu %7s\n", static_cast<int>(width), b.name.c_str(), b.combinations,
                b.excluded, b.jobs, b.new_jobs,
                b.plans == 0 ? "-" : (std::to_string(b.plans) + (b.plans_generated ? " gen" : "")).c_str());
  for (const auto& b : file.grid) {
    if (b.plans.stagewise)
      std::printf("  %s: a stage-wise plan search: the first race's plans; the coordinator adds each next race's\n",
                  b.name.c_str());
    else if (b.halving)
      std::printf("  %s: a halving search: the first rung's jobs; the coordinator adds the promoted ones'\n",
                  b.name.c_str());
    if (b.halving && !b.halving->seeds.empty()) {
      std::string counts;
      for (const int n : b.halving->seeds) counts.append(counts.empty() ? "" : " / ").append(std::to_string(n));
      std::printf("  %s: seeds per rung %s (the promoted configurations' new seeds start at episode 0)\n",
                  b.name.c_str(), counts.c_str());
    }
  }
  std::printf("plans generated: %zu\n", e.plans_generated);
  std::printf("distinct configurations: %zu\n", e.configurations);
  std::printf("total jobs: %zu\n", e.jobs.size());
}

}  // namespace

void register_sweep_command(CLI::App& app, Action& action) {
  CLI::App* sweep = app.add_subcommand("sweep", "sweep files: expand and check them");
  sweep->require_subcommand(1);

  struct ExpandOptions {
    std::string file;
    bool json = false;
  };
  auto options = std::make_shared<ExpandOptions>();
  CLI::App* expand = sweep->add_subcommand(
      "expand", "validate a sweep file and expand it into jobs (no database): job counts per block, plans "
                "generated, distinct configurations; --json prints every job. Exit 2 on an invalid file.");
  expand->add_option("FILE", options->file, "the sweep file (JSON, comments allowed)")->required();
  expand->add_flag("--json", options->json, "print every job (id, configuration, block, assignment, spec) as JSON");
  expand->callback([options, &action] {
    action = [options] {
      const sweep::SweepFile file = sweep::load_sweep_file(options->file);
      const sweep::Expansion expansion = sweep::expand(file);
      if (options->json)
        std::cout << sweep::expansion_to_json(file, expansion).dump(2) << "\n";
      else
        print_summary(file, expansion);
      return kExitOk;
    };
  });
}

}  // namespace sprout::cli
