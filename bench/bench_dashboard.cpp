// bench_dashboard: the dashboard's figure page at the paper's scale. A database of 20 configurations x 60 seeds x
// 2,000 learning episodes (2.4 M curve rows, one transfer per run), served by dashboard::Server in this process;
// headless Chromium (Debian's, through ChromeDriver) opens the figure page of all 20 configurations.
//   db_build_s           writing the database through the store (record_result)
//   api_figure_cold_s    the first /api/figure: every curve loaded and aggregated (sprout_report)
//   api_figure_warm_ms   the next one, from the cache (median of 5)
//   figure_bytes         the answer's JSON; figure_bytes_gzip as sent to a browser (Accept-Encoding: gzip)
//   first_render_cold_s  a fresh server: from the browser's navigation to the figure drawn (window.sproutFigure)
//   first_render_warm_s  the same, aggregation cached (a page opened while others watch)
//                        (both in a browser that has opened the page once: its own start-up is not counted)
//   page_draw_ms         the page's own time for its first chart draw (dygraphs, 20 series x 2,000 points)
// Prints one JSON object. Usage: bench_dashboard [configurations (20)] [seeds (60)] [episodes (2000)]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "dashboard/browser_fixture.hpp"
#include "sprout/ingest/sweep_store.hpp"
#include "sprout/dashboard/api.hpp"
#include "sprout/dashboard/server.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/store/database.hpp"
#include "sprout/store/store.hpp"
#include "sprout/sweep/sweep.hpp"
#include "sprout/util/build_info.hpp"
#include "sprout/util/log.hpp"

using namespace sprout;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

namespace {

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// A learning curve like the paper's: a rise toward a level that differs per configuration, seed noise, a dip at
// the transfer.
protocol::JobResult make_result(const std::string& job_id, int config, int seed, int episodes) {
  protocol::JobResult r;
  r.job_id = job_id;
  r.build_id = "bench build";
  const int transfer = episodes / 4 + 7 * seed;
  for (int e = 0; e < episodes; ++e) {
    const double level = 5.0 * config + 0.3 * std::sin(seed * 1.7 + config);
    const double value = level * (1 - std::exp(-e / 300.0)) + std::sin(e * 0.37 + seed) - (e == transfer ? 3.0 : 0.0);
    r.learning.push_back({e, 1000, value, value / 2, e >= transfer ? 1 : 0});
    r.tests.push_back({e, 0, 1000, value, value / 2});
  }
  r.transfers.push_back({transfer, 1});
  r.final_actor = {{0.5}, {}, {1.0}, {1.0}, episodes - 1};
  r.best_actor = r.final_actor;
  r.wall_time_s = 1.0;
  return r;
}

void build_db(const std::string& path, int configurations, int seeds, int episodes) {
  auto store = store::Store::open(path);
  std::vector<store::NewJob> jobs;
  for (int c = 0; c < configurations; ++c)
    for (int s = 0; s < seeds; ++s) {
      protocol::JobSpec spec = protocol::parse_job_spec(
          json{{"env", {{"name", "dummy"}, {"params", {{"steps", c + 1}}}}}, {"algorithm", {{"name", "dummy"}}},
               {"budget", {{"learning_episodes", episodes}, {"test_episodes", 1}}}},
          "bench spec");
      spec.seed = static_cast<std::uint64_t>(s);
      jobs.push_back(ingest::to_new_job(sweep::expanded_job(spec, {"grid", "env.params.steps=" + std::to_string(c + 1)})));
    }
  (void)store.add_sweep("paper-scale", "bench_dashboard", 0, "", jobs, 0.0);
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const int c = static_cast<int>(i) / seeds, s = static_cast<int>(i) % seeds;
    (void)store.record_result(make_result(jobs[i].id, c, s, episodes), 1.0);
  }
}

struct Render {
  double seconds = 0, draw_ms = 0;
};

// Opens the figure page of every configuration and waits until the chart is drawn.
Render render(browser_test::Browser& browser, const std::string& url, std::size_t series) {
  browser.go("about:blank");
  const auto start = Clock::now();
  browser.go(url + "#/figure/paper-scale?view=paper");
  if (!browser.wait_for("window.sproutFigure && window.sproutFigure.series.length === " + std::to_string(series),
                        std::chrono::seconds(300)))
    throw std::runtime_error("the figure page did not draw within 300 s");
  Render out;
  out.seconds = seconds_since(start);
  out.draw_ms = browser.run("return window.sproutFigure.drawMs || 0;").get<double>();
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const int configurations = argc > 1 ? std::atoi(argv[1]) : 20;
  const int seeds = argc > 2 ? std::atoi(argv[2]) : 60;
  const int episodes = argc > 3 ? std::atoi(argv[3]) : 2000;
  util::setup_logging("warn");
  const auto dir = std::filesystem::temp_directory_path() / ("sprout_bench_dashboard_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string db = (dir / "paper.db").string();

  auto t = Clock::now();
  build_db(db, configurations, seeds, episodes);
  const double build_s = seconds_since(t);
  std::int64_t rows = 0;
  {
    auto store = store::Store::open_read_only(db);
    rows = store.database().pragma_int("SELECT COUNT(*) FROM curves");
  }

  // The API alone: cold, then cached.
  dashboard::ServerOptions options;
  options.address = "127.0.0.1:0";
  auto api = std::make_shared<dashboard::Api>(db, nullptr);
  dashboard::Server server(api, options);
  httplib::Client client("127.0.0.1", server.port());
  client.set_read_timeout(600);
  t = Clock::now();
  const auto cold = client.Get("/api/figure?sweep=paper-scale&view=paper");
  const double cold_s = seconds_since(t);
  if (!cold || cold->status != 200) throw std::runtime_error("/api/figure failed");
  std::vector<double> warm;
  for (int i = 0; i < 5; ++i) {
    t = Clock::now();
    (void)client.Get("/api/figure?sweep=paper-scale&view=paper");
    warm.push_back(seconds_since(t) * 1000);
  }
  std::sort(warm.begin(), warm.end());
  const auto gz = client.Get("/api/figure?sweep=paper-scale&view=paper", {{"Accept-Encoding", "gzip"}});
  const std::string gz_length = gz ? gz->get_header_value("Content-Length") : "";

  json out = {{"bench", "dashboard"}, {"build_id", util::build_id()}, {"configurations", configurations},
              {"seeds", seeds}, {"episodes", episodes}, {"curve_rows", rows}, {"db_build_s", build_s},
              {"api_figure_cold_s", cold_s}, {"api_figure_warm_ms", warm[2]}, {"figure_bytes", cold->body.size()},
              {"figure_bytes_gzip", gz_length.empty() ? json() : json(std::stoll(gz_length))}};
  if (browser_test::browser_available()) {
    browser_test::Browser browser;
    (void)render(browser, server.url(), static_cast<std::size_t>(configurations));  // the browser's own start
    const Render warm_render = render(browser, server.url(), static_cast<std::size_t>(configurations));
    // A fresh server: its first figure aggregates.
    auto fresh_api = std::make_shared<dashboard::Api>(db, nullptr);
    dashboard::Server fresh(fresh_api, options);
    const Render cold_render = render(browser, fresh.url(), static_cast<std::size_t>(configurations));
    out["first_render_warm_s"] = warm_render.seconds;
    out["first_render_cold_s"] = cold_render.seconds;
    out["page_draw_ms"] = warm_render.draw_ms;
  } else {
    out["browser"] = "none: install chromium and chromium-driver for the render times";
  }
  std::filesystem::remove_all(dir);
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
