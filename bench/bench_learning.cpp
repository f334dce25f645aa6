// bench_learning: the first learning on a real env. Runs the job specs given on the command line (default:
// bench/jobs/half_cheetah_ddpg.json and half_cheetah_nfac.json: Half-Cheetah, no DL, one seed, 300 episodes),
// writes each result to OUT_DIR/<name>.result.json, the test curves to OUT_DIR/learning_curves.svg and .csv,
// and prints one JSON object: per job the best undiscounted test return, the first episode whose test return
// reaches 100 and the zero-action baseline for comparison.
// Usage: bench_learning [--out OUT_DIR] [JOB.json ...]
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "sprout/envs/env.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/runner/runner.hpp"
#include "sprout/util/build_info.hpp"

using namespace sprout;

namespace {

struct Series {
  std::string name;
  std::vector<double> test_return;
};

// A plain line chart of the test returns (thin) and their running maximum (thick) per job.
void write_svg(const std::string& path, const std::vector<Series>& series) {
  const double w = 800, h = 420, left = 70, right = 20, top = 40, bottom = 50;
  double lo = 0, hi = 0;
  std::size_t n = 1;
  for (const auto& s : series) {
    for (double v : s.test_return) lo = std::min(lo, std::max(v, -400.0)), hi = std::max(hi, v);
    n = std::max(n, s.test_return.size());
  }
  const auto x = [&](double e) { return left + (w - left - right) * e / double(n - 1 ? n - 1 : 1); };
  const auto y = [&](double v) { return top + (h - top - bottom) * (hi - std::max(v, lo)) / (hi - lo); };
  const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
  std::ofstream out(path);
  out << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w << "' height='" << h << "' font-family='sans-serif' font-size='12'>\n"
      << "<rect width='100%' height='100%' fill='white'/>\n"
      << "<text x='" << w / 2 << "' y='22' text-anchor='middle' font-size='15'>Half-Cheetah, no DL, seed 0: test return per learning episode</text>\n";
  for (int k = 0; k <= 5; ++k) {  // y grid
    const double v = lo + (hi - lo) * k / 5;
    out << "<line x1='" << left << "' x2='" << w - right << "' y1='" << y(v) << "' y2='" << y(v) << "' stroke='#ddd'/>"
        << "<text x='" << left - 6 << "' y='" << y(v) + 4 << "' text-anchor='end'>" << int(v) << "</text>\n";
  }
  for (int k = 0; k <= 6; ++k) {  // x ticks
    const double e = double(n - 1) * k / 6;
    out << "<text x='" << x(e) << "' y='" << h - bottom + 18 << "' text-anchor='middle'>" << int(e) << "</text>\n";
  }
  out << "<text x='" << w / 2 << "' y='" << h - 10 << "' text-anchor='middle'>learning episode</text>"
      << "<text transform='translate(16," << h / 2 << ") rotate(-90)' text-anchor='middle'>undiscounted test return (500 steps)</text>\n";
  for (std::size_t i = 0; i < series.size(); ++i) {
    std::string raw, best;
    double running = -1e300;
    for (std::size_t e = 0; e < series[i].test_return.size(); ++e) {
      running = std::max(running, series[i].test_return[e]);
      raw += (e ? " L" : "M") + std::to_string(x(double(e))) + "," + std::to_string(y(series[i].test_return[e]));
      best += (e ? " L" : "M") + std::to_string(x(double(e))) + "," + std::to_string(y(running));
    }
    out << "<path d='" << raw << "' fill='none' stroke='" << colors[i % 4] << "' stroke-opacity='0.45' stroke-width='1'/>\n"
        << "<path d='" << best << "' fill='none' stroke='" << colors[i % 4] << "' stroke-width='2.5'/>\n"
        << "<text x='" << left + 12 << "' y='" << top + 18 + 16 * i << "' fill='" << colors[i % 4] << "'>" << series[i].name
        << " (thin: test return, thick: best so far)</text>\n";
  }
  out << "</svg>\n";
}

double zero_action_return(const protocol::JobSpec& spec) {
  auto env = envs::make_env(spec.env.name, spec.env.params);
  env->reset(0);
  const std::vector<double> zero(static_cast<std::size_t>(env->info().action_dim), 0.0);
  double total = 0;
  for (;;) {
    const auto& r = env->step(zero);
    total += r.reward;
    if (r.terminated || r.truncated || r.diverged) return total;
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string out_dir = "out/bench_learning";
  std::vector<std::string> jobs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out_dir = argv[++i];
    else jobs.push_back(a);
  }
  if (jobs.empty()) jobs = {std::string(SPROUT_SOURCE_DIR) + "/bench/jobs/half_cheetah_ddpg.json",
                            std::string(SPROUT_SOURCE_DIR) + "/bench/jobs/half_cheetah_nfac.json"};
  std::filesystem::create_directories(out_dir);
  nlohmann::json report = {{"bench", "learning"}, {"build_id", util::build_id()}};
  std::vector<Series> series;
  std::ofstream csv(out_dir + "/learning_curves.csv");
  csv << "job,episode,test_return,test_discounted_return,train_return\n";
  for (const auto& path : jobs) {
    const auto spec = protocol::load_job_spec(path);
    const std::string name = std::filesystem::path(path).stem().string();
    std::fprintf(stderr, "%s: %d episodes...\n", name.c_str(), spec.budget.learning_episodes);
    const auto result = runner::run_job(spec);
    std::ofstream(out_dir + "/" + name + ".result.json") << protocol::to_json(result).dump() << "\n";
    Series s{name, {}};
    int first_100 = -1;
    double best = -1e300;
    for (const auto& t : result.tests) {
      if (t.index != 0) continue;
      s.test_return.push_back(t.return_);
      best = std::max(best, t.return_);
      if (first_100 < 0 && t.return_ >= 100.0) first_100 = t.episode;
      csv << name << "," << t.episode << "," << t.return_ << "," << t.discounted_return << ","
          << result.learning[static_cast<std::size_t>(t.episode)].return_ << "\n";
    }
    series.push_back(s);
    report[name] = {{"best_test_return", best},
                    {"best_mean_speed_m_per_s", best / spec.env.params.at("max_steps")  /* sum of dx/0.05 over T steps = mean speed * T */},
                    {"first_episode_reaching_100", first_100},
                    {"zero_action_return", zero_action_return(spec)},
                    {"episodes", result.learning.size()},
                    {"status", result.status == protocol::JobStatus::completed ? "completed" : "diverged"},
                    {"wall_time_s", result.wall_time_s}};
  }
  write_svg(out_dir + "/learning_curves.svg", series);
  std::printf("%s\n", report.dump(2).c_str());
}
