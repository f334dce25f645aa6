// The dashboard in a real browser (headless Chromium through ChromeDriver) against a real coordinator (`sprout serve
// --http`) while real workers run a dummy-env sweep: the rendered page, not the HTML sent. The numbers shown equal
// `sprout status --json` as the sweep advances, every page opens while it runs, the page updates without a reload, the figure draws a line and a
// band per configuration, and markup in names and messages stays text. SPROUT_SCREENSHOTS=DIR saves a screenshot
// of each page there (docs/dashboard/).
#include <cstdlib>
#include <regex>

#include <catch2/catch.hpp>

#include "dashboard/browser_fixture.hpp"
#include "fixtures/cluster_fixture.hpp"
#include "dashboard/dashboard_fixture.hpp"

using namespace sprout;
using namespace sprout::cluster_test;
using namespace sprout::browser_test;
using nlohmann::json;

namespace {

// `sprout status --json` from the coordinator, as a user would run it.
json cli_status(Cluster& c) {
  const std::string log = c.file("status-" + std::to_string(std::rand()) + ".log");
  Process p({SPROUT_CLI_EXE, "status", "--json", "-c", c.endpoint()}, log);
  REQUIRE(p.wait_exit(30s) == 0);
  const std::string text = p.log();
  return json::parse(text.substr(text.find('{')));
}

// The sweep row's numbers as the page shows them, and the page's refresh count.
json shown_sweep(Browser& b, const std::string& sweep) {
  return b.run("const row = document.querySelector('#sweeps tr[data-sweep=\"" + sweep + "\"]');"
               "if (!row) return null; const out = {};"
               "row.querySelectorAll('[data-field]').forEach(td => out[td.dataset.field] = Number(td.textContent));"
               "return {fields: out, generation: Number(document.body.dataset.generation)};");
}

// Pixels of the figure's canvases in each series' colour: opaque (its median line) and at the band's alpha (its
// quartile band).
json series_pixels(Browser& b) {
  return b.run(R"(
    const f = window.sproutFigure;
    const rgb = c => { const m = c.match(/^#(..)(..)(..)$/); return m ? m.slice(1).map(h => parseInt(h, 16))
                       : c.match(/\d+/g).slice(0, 3).map(Number); };
    const near = (d, i, c) => Math.abs(d[i] - c[0]) <= 40 && Math.abs(d[i + 1] - c[1]) <= 40 && Math.abs(d[i + 2] - c[2]) <= 40;
    const out = f.series.map(s => ({id: s.id, line: 0, band: 0}));
    const bandAlpha = f.fillAlpha * 255;
    for (const canvas of document.querySelectorAll('#figure canvas')) {
      const d = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
      for (let i = 0; i < d.length; i += 4) {
        if (d[i + 3] === 0) continue;
        f.series.forEach((s, k) => {
          if (!near(d, i, rgb(s.color))) return;
          if (d[i + 3] >= 230) out[k].line++;
          else if (Math.abs(d[i + 3] - bandAlpha) <= 12) out[k].band++;
        });
      }
    }
    return out;)");
}

}  // namespace

TEST_CASE("in a real browser the dashboard of a running sweep shows sprout status's numbers, live", "[browser]") {
  SPROUT_SKIP_WITHOUT_BROWSER();
  Cluster c;
  c.start_coordinator({"--http", "127.0.0.1:0", "--max-attempts", "1"});
  std::smatch m;
  const std::string log = c.coordinator().log();
  REQUIRE(std::regex_search(log, m, std::regex("dashboard at (http://127\\.0\\.0\\.1:[0-9]+/)")));
  const std::string url = m[1];
  // One slow job (60 s, leased first) that keeps the sweep open while every page is opened, even on a loaded machine
  // (30 s was not enough beside a running experiment); two configurations of 8 seeds, each job about 1.5 s; and one
  // job that fails.
  json sweep = dummy_sweep("live", 8, 100, 15);
  sweep["grid"] = json::array({{{"name", "slow"}, {"seeds", 1}, {"set", {{"algorithm.params.sleep_ms", 4000}}}},
                               {{"name", "steps"}, {"axes", {{"env.params.steps", {5, 20}}}}},
                               {{"name", "broken"}, {"seeds", 1}, {"set", {{"algorithm.params.fail_at", 3}}}}});
  c.submit(sweep);
  c.start_worker("w1");
  c.start_worker("w2");
  const auto done_of = [&](int steps) {
      return c.count("SELECT COUNT(*) FROM jobs WHERE state = 'done' AND spec LIKE '%\"steps\":" + std::to_string(steps) + "%'");
  };

  // Sweeps: while the sweep runs, the numbers shown lie between two looks of `sprout status --json` around the read,
  // and they grow without a reload.
  Browser b;
  b.go(url + "#/");
  REQUIRE(page_ready(b));
  b.run("window.sproutMarker = 42; return 0;");  // gone if the page reloads
  std::int64_t first_done = -1, first_generation = -1;
  json shown;
  for (int sample = 0; sample < 6; ++sample) {
    const json before = cli_status(c)["sweeps"][0];
    shown = shown_sweep(b, "live");
    const json after = cli_status(c)["sweeps"][0];
    REQUIRE(shown.is_object());
    const json& f = shown["fields"];
    INFO("before " << before.dump() << " shown " << f.dump() << " after " << after.dump());
    CHECK(f["total"] == before["total"]);
    // The page shows a moment of the sweep: no later than the second look, within a refresh of the first.
    for (const char* key : {"done", "failed"}) {
      CHECK(f[key].get<std::int64_t>() <= after[key].get<std::int64_t>());
      CHECK(f[key].get<std::int64_t>() + 4 >= before[key].get<std::int64_t>());
    }
    if (first_done < 0) first_done = f["done"], first_generation = shown["generation"];
    std::this_thread::sleep_for(700ms);
  }
  REQUIRE_FALSE(c.finished("live"));
  CHECK(shown["fields"]["done"].get<std::int64_t>() > first_done);
  CHECK(shown["generation"].get<std::int64_t>() > first_generation);
  CHECK(b.run("return window.sproutMarker;") == 42);  // updated in place, never reloaded
  CHECK(b.run("return document.querySelector('#eta') !== null && document.querySelector('#throughput') !== null;") == true);
  CHECK(b.wait_for("document.body.innerText.includes('fail_at reached')"));  // the failure and its message
  maybe_screenshot(b, "test-sweeps");

  // Workers: one row per worker of the coordinator, and the jobs they run.
  b.go(url + "#/workers");
  REQUIRE(page_ready(b));
  const json workers = cli_status(c)["workers"];
  REQUIRE(workers.size() == 2);
  CHECK(b.wait_for("document.querySelectorAll('#workers tr[data-worker]').length === 2"));
  for (const auto& w : workers)
    CHECK(b.run("return !!document.querySelector('#workers tr[data-worker=\"" + w["worker_id"].get<std::string>() + "\"]');") == true);
  CHECK(b.wait_for("document.querySelector('#workers [data-field=running] [data-job]') !== null", 5s));
  maybe_screenshot(b, "workers");

  // Configurations: four.
  b.go(url + "#/sweep/live");
  REQUIRE(page_ready(b));
  CHECK(b.wait_for("document.querySelectorAll('#configurations tr[data-configuration]').length === 4"));
  CHECK(b.wait_for("document.querySelector('#configurations').innerText.includes('/8')"));
  maybe_screenshot(b, "test-configurations");

  // The figure of the two configurations, once each has three runs: a median line and a quartile band each.
  REQUIRE(eventually([&] { return done_of(5) >= 3 && done_of(20) >= 3; }, 60s));
  std::vector<std::string> configurations;
  {
    auto store = store::Store::open_read_only(c.db());
    auto q = store.database().query("SELECT DISTINCT configuration FROM jobs WHERE state = 'done' ORDER BY configuration");
    while (q->step()) configurations.push_back(q->column_text(0));
  }
  REQUIRE(configurations.size() == 2);
  b.go(url + "#/figure/live?view=paper&configs=" + configurations[0] + "," + configurations[1]);
  REQUIRE(page_ready(b));
  REQUIRE(b.wait_for("window.sproutFigure && window.sproutFigure.series.length === 2"));
  const json pixels = series_pixels(b);
  INFO(pixels.dump());
  for (const auto& s : pixels) {
    CHECK(s["line"].get<int>() >= 100);
    CHECK(s["band"].get<int>() >= 100);
  }
  // (figure.png is of real data: docs/dashboard/README.md)
  b.go(url + "#/figure/live?view=episode&configs=" + configurations[0] + "," + configurations[1]);
  REQUIRE(page_ready(b));
  CHECK(b.wait_for("window.sproutFigure && window.sproutFigure.series.length === 2"));
  CHECK_FALSE(c.finished("live"));  // every page so far was opened while the sweep ran

  // The failed job's page: its message.
  std::string failed;
  {
    auto store = store::Store::open_read_only(c.db());
    auto q = store.database().query("SELECT id FROM jobs WHERE state = 'failed'");
    REQUIRE(q->step());
    failed = q->column_text(0);
  }
  b.go(url + "#/job/" + failed);
  REQUIRE(page_ready(b));
  CHECK(b.wait_for("document.body.innerText.includes('fail_at reached at learning episode 3')"));
  CHECK(b.wait_for("document.querySelector('#spec') && document.querySelector('#spec').textContent.includes('fail_at')"));
  maybe_screenshot(b, "job");

  // Once finished, the sweeps page catches up to exactly what `sprout status --json` says, and no worker shows a
  // job as running.
  REQUIRE(eventually([&] { return c.finished("live"); }, 90s));
  b.go(url + "#/");
  REQUIRE(page_ready(b));
  const json final_status = cli_status(c)["sweeps"][0];
  CHECK(final_status["done"] == 17);
  CHECK(final_status["failed"] == 1);
  std::string same = "(() => { const r = document.querySelector('#sweeps tr[data-sweep=\"live\"]'); if (!r) return false;";
  for (const char* key : {"total", "pending", "running", "done", "failed", "diverged", "cancelled"})
    same += "if (Number(r.querySelector('[data-field=\"" + std::string(key) + "\"]').textContent) !== " +
            std::to_string(final_status[key].get<std::int64_t>()) + ") return false;";
  same += "return true; })()";
  CHECK(b.wait_for(same, 10s));
  b.go(url + "#/workers");
  REQUIRE(page_ready(b));
  CHECK(b.wait_for("[...document.querySelectorAll('#workers [data-field=running]')].every(td => !td.querySelector('[data-job]'))", 5s));
}

TEST_CASE("in a real browser markup in a sweep, a block and an error message is shown as text and never runs", "[browser]") {
  SPROUT_SKIP_WITHOUT_BROWSER();
  Cluster c;
  dashboard_test::Names names;
  names.sweep = "<script>window.pwned=1</script>";
  names.block = "<img src=x onerror=\"window.pwned=2\">";
  names.label = "<b onmouseover=window.pwned=3>label</b>";
  names.description = "<iframe src=javascript:window.pwned=4></iframe>";
  names.failure = "<img src=x onerror=window.pwned=5><script>window.pwned=6</script>";
  dashboard_test::Made made;
  {
    auto store = store::Store::open(c.db());
    made = dashboard_test::make_sweep(store, names);
  }
  Process dash({SPROUT_CLI_EXE, "dashboard", "--db", c.db(), "--http", "127.0.0.1:0"}, c.file("dashboard.log"));
  std::smatch m;
  std::string log;
  REQUIRE(eventually([&] { log = dash.log(); return std::regex_search(log, m, std::regex("dashboard at (http://[^ \n]+)")); }, 10s));
  const std::string url = m[1];
  Browser b;
  const std::string encoded = b.run("return encodeURIComponent(" + json(names.sweep).dump() + ");");
  for (const std::string& page : std::vector<std::string>{"#/", "#/sweep/" + encoded, "#/figure/" + encoded, "#/job/" + made.failed_job,
                                 "#/job/" + made.jobs[0]}) {
    INFO(page);
    b.go(url + page);
    REQUIRE(page_ready(b));
    std::this_thread::sleep_for(300ms);  // an injected handler would have run by now
    CHECK(b.run("return window.pwned === undefined;") == true);
    // The job page's own gait strip is the one image (its source is our endpoint, never the data).
    CHECK(b.run("return document.querySelectorAll('img:not(#gait-image), iframe, b, #figure script, main script')"
                ".length;") == 0);
  }
  b.go(url + "#/");
  REQUIRE(page_ready(b));
  CHECK(b.wait_for("document.body.innerText.includes(" + json(names.sweep).dump() + ")"));
  CHECK(b.wait_for("document.body.innerText.includes(" + json(names.failure).dump() + ")"));
  b.go(url + "#/sweep/" + encoded);
  REQUIRE(page_ready(b));
  CHECK(b.wait_for("document.body.innerText.includes(" + json(names.block).dump() + ")"));
  // The label on the configuration's page (the runs table has a column per axis instead).
  b.go(url + "#/configuration/" + made.configurations[0] + "?sweep=" + encoded);
  REQUIRE(page_ready(b));
  CHECK(b.wait_for("document.body.innerText.includes(" + json(names.label + "=10").dump() + ")"));
  CHECK(b.run("return window.pwned === undefined && document.querySelectorAll('img, iframe, b').length === 0;") == true);
  dash.kill(SIGTERM);
  CHECK(dash.wait_exit(10s) == 0);
}
