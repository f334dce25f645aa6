// The runs browser in a real browser (headless Chromium through ChromeDriver) over a database that `sprout run` filled
// with dummy-env sweeps: a grid over two axes and a successive-halving search whose configurations tie. The runs
// table has a column per varied axis, sorting, filtering and grouping change what it shows, the CSV holds its rows,
// a finished sweep's job page is reached by clicks alone, the parallel coordinates and the rung plot draw a line per
// configuration, the standings rank as `sprout query search` does, and the sweeps page gives each sweep its
// throughput and ETA. SPROUT_SCREENSHOTS=DIR saves the pages there (docs/dashboard/).
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>

#include <catch2/catch.hpp>

#include "dashboard/browser_fixture.hpp"
#include "fixtures/cluster_fixture.hpp"

using namespace sprout;
using namespace sprout::cluster_test;
using namespace sprout::browser_test;
using nlohmann::json;

namespace {

// `sprout ARGS...` to completion; its output from the first '{' or '[' on, as JSON.
json cli_json(Cluster& c, std::vector<std::string> args) {
  static int runs = 0;
  args.insert(args.begin(), SPROUT_CLI_EXE);
  Process p(args, c.file("cli-" + std::to_string(++runs) + ".log"));
  REQUIRE(p.wait_exit(60s) == 0);
  const std::string text = p.log();
  return json::parse(text.substr(text.find_first_of("{[")));
}

void run_sweep(Cluster& c, const json& sweep) {
  const std::string file = c.file(sweep["name"].get<std::string>() + ".json");
  std::ofstream(file) << sweep.dump();
  Process run({SPROUT_CLI_EXE, "run", file, "--db", c.db(), "--workers", "2", "--checkpoint-dir", c.file("checkpoints")},
              c.file("run-" + sweep["name"].get<std::string>() + ".log"));
  REQUIRE(run.wait_exit(120s) == 0);
}

// The runs table's rows as the page shows them: per row its configuration and its cells' text by field.
json shown_rows(Browser& b) {
  return b.run("return [...document.querySelectorAll('#configurations tbody tr[data-configuration]')].map(tr => {"
               "const out = {configuration: tr.dataset.configuration};"
               "tr.querySelectorAll('td[data-field]').forEach(td => out[td.dataset.field] = td.textContent.trim());"
               "return out; });");
}

std::string click(const std::string& selector) {
  return "const el = document.querySelector(" + json(selector).dump() + "); if (!el) return false; el.click(); return true;";
}

}  // namespace

TEST_CASE("in a real browser the runs browser shows a sweep's axes, its search's standings, plots and a click path to a job",
          "[dashboard][browser]") {
  SPROUT_SKIP_WITHOUT_BROWSER();
  Cluster c;
  // A grid over two axes: steps changes the returns (10 or 40 steps an episode), sleep_ms does not.
  json grid = dummy_sweep("grid", 3, 0, 12);
  grid["grid"] = json::array({{{"name", "g"}, {"axes", {{"env.params.steps", {10, 40}}, {"algorithm.params.sleep_ms", {0, 1}}}}}});
  run_sweep(c, grid);
  Process dash({SPROUT_CLI_EXE, "dashboard", "--db", c.db(), "--http", "127.0.0.1:0"}, c.file("dashboard.log"));
  std::smatch m;
  std::string log;
  REQUIRE(eventually([&] { log = dash.log(); return std::regex_search(log, m, std::regex("dashboard at (http://[^ \n]+)")); }, 10s));
  const std::string url = m[1];
  Browser b(1400, 1000);

  // The sweeps page: the grid is finished, with its own throughput, between two looks of `sprout status --db` (its
  // rate only falls while nothing new arrives), and its ETA says finished.
  const double before = cli_json(c, {"status", "--db", c.db(), "--json"})["throughput_per_h"];
  b.go(url + "#/");
  REQUIRE(page_ready(b));
  REQUIRE(b.wait_for("document.querySelector('#sweeps tr[data-sweep=\"grid\"] [data-field=throughput]')"));
  const double shown_rate = std::stod(
      b.run("return document.querySelector('#sweeps tr[data-sweep=\"grid\"] [data-field=throughput]').textContent;")
          .get<std::string>());
  const double after = cli_json(c, {"status", "--db", c.db(), "--json"})["throughput_per_h"];
  CHECK(before > 0);
  CHECK(shown_rate <= before + 0.05);
  CHECK(shown_rate >= after - 0.05);
  CHECK(b.run("return document.querySelector('#sweeps tr[data-sweep=\"grid\"] [data-field=eta]').textContent;") == "finished");
  CHECK(b.run("return document.querySelector('#sweeps tr[data-sweep=\"grid\"] .badge').textContent;") == "finished");
  // Each table has its CSV button, and its CSV has a header and a line per sweep shown.
  CHECK(b.run("return document.querySelector('#sweeps').parentElement.querySelector('.csv-button') !== null;") == true);
  const std::string sweeps_csv = b.run("return Sprout.tableCsv(document.querySelector('#sweeps'));");
  CHECK(sweeps_csv.rfind("Sweep,State,", 0) == 0);
  CHECK(std::count(sweeps_csv.begin(), sweeps_csv.end(), '\n') == 1 + 1);  // the grid sweep alone so far
  CHECK(sweeps_csv.find("\ngrid,finished,") != std::string::npos);

  // Sweeps page -> the sweep's configurations -> a configuration -> its seed's job page, by clicks alone.
  REQUIRE(b.run(click("#sweeps tr[data-sweep=\"grid\"] a")) == true);
  REQUIRE(b.wait_for("location.hash === '#/sweep/grid' && document.querySelectorAll('#configurations tr[data-configuration]').length === 4"));
  const json axes = b.run("return [...document.querySelectorAll('#configurations th[data-sort]')].map(th => th.dataset.sort);");
  INFO(axes.dump());
  // One column per varied axis, not one concatenated label.
  CHECK(std::count(axes.begin(), axes.end(), "axis:env.params.steps") == 1);
  CHECK(std::count(axes.begin(), axes.end(), "axis:algorithm.params.sleep_ms") == 1);
  CHECK(std::count(axes.begin(), axes.end(), "label") == 0);
  json rows = shown_rows(b);
  REQUIRE(rows.size() == 4);
  std::map<std::string, std::pair<std::string, std::string>> axis_of;  // id -> (steps, sleep_ms) shown
  for (const auto& r : rows) axis_of[r["configuration"]] = {r["axis:env.params.steps"], r["axis:algorithm.params.sleep_ms"]};
  // Each row's axis cells are its configuration's values, as its spec holds them.
  {
    auto store = store::Store::open_read_only(c.db());
    for (const auto& [id, values] : axis_of) {
      auto q = store.database().query("SELECT spec FROM jobs WHERE configuration = ?1 LIMIT 1");
      q->bind(1, id);
      REQUIRE(q->step());
      const json spec = json::parse(q->column_text(0));
      CHECK(values.first == std::to_string(spec["env"]["params"]["steps"].get<int>()));
      CHECK(values.second == std::to_string(spec["algorithm"]["params"]["sleep_ms"].get<int>()));
    }
  }
  // Sorting by steps, twice: ascending then descending.
  REQUIRE(b.run(click("#configurations th[data-sort=\"axis:env.params.steps\"]")) == true);
  rows = shown_rows(b);
  CHECK(rows[0]["axis:env.params.steps"] == "10");
  CHECK(rows[3]["axis:env.params.steps"] == "40");
  REQUIRE(b.run(click("#configurations th[data-sort=\"axis:env.params.steps\"]")) == true);
  rows = shown_rows(b);
  CHECK(rows[0]["axis:env.params.steps"] == "40");
  CHECK(rows[3]["axis:env.params.steps"] == "10");
  // The filter: "column=value" keeps the rows with that value there, other text the rows with it anywhere.
  b.run("window.pageErrors = []; window.addEventListener('error', e => window.pageErrors.push(e.message)); return 0;");
  b.run("const f = document.querySelector('#runs-filter'); f.value = 'env.params.steps=40'; f.dispatchEvent(new Event('input')); return 0;");
  rows = shown_rows(b);
  CHECK(rows.size() == 2);
  for (const auto& r : rows) CHECK(r["axis:env.params.steps"] == "40");
  b.run("const f = document.querySelector('#runs-filter'); f.value = " + json(axis_of.begin()->first.substr(0, 12)).dump() +
        "; f.dispatchEvent(new Event('input')); return 0;");
  rows = shown_rows(b);
  REQUIRE(rows.size() == 1);
  CHECK(rows[0]["configuration"] == axis_of.begin()->first);
  b.run("const f = document.querySelector('#runs-filter'); f.value = ''; f.dispatchEvent(new Event('input')); return 0;");
  CHECK(shown_rows(b).size() == 4);
  // Group by steps: two groups, each with the median of its configurations' final score (two: their mean).
  b.run("const s = document.querySelector('#group-by'); s.value = 'axis:env.params.steps'; s.dispatchEvent(new Event('change')); return 0;");
  const json groups = b.run("return [...document.querySelectorAll('#groups tbody tr')].map(tr => ({group: tr.dataset.group,"
                            "n: tr.querySelector('[data-field=n]').textContent, median: tr.querySelector('[data-field=median]').textContent}));");
  INFO(groups.dump() << " " << b.run("return window.pageErrors;").dump());
  REQUIRE(groups.size() == 2);
  const json configs = cli_json(c, {"query", "--db", c.db(), "--json", "best", "--sweep", "grid", "--top", "9"});
  std::map<std::string, std::vector<double>> finals;  // steps -> final medians
  for (const auto& row : configs) finals[axis_of[row["configuration"]].first].push_back(row["final_median"]);
  for (const auto& g : groups) {
    const auto& v = finals[g["group"]];
    REQUIRE(v.size() == 2);
    CHECK(g["n"] == "2");
    const double median = (v[0] + v[1]) / 2;
    const std::string expected = b.run("return Sprout.score(" + json(median).dump() + ");");
    CHECK(g["median"] == expected);
  }
  // The CSV: a header naming each axis, a row per configuration shown.
  REQUIRE(b.run(click("#runs-csv")) == true);
  const std::string csv = b.run("return window.sproutRunsCsv || '';");
  CHECK(csv.find("env.params.steps") != std::string::npos);
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 5);
  for (const auto& [id, values] : axis_of) CHECK(csv.find(id) != std::string::npos);
  // Parallel coordinates: one polyline per configuration. Brushing the upper half of the score's axis keeps the
  // configurations whose final score is in the upper half of the range, in the plot and in the table.
  CHECK(b.run("return document.querySelectorAll('#parallel-svg polyline.pc-line').length;") == 4);
  b.run(R"(const axis = document.querySelector('#parallel-svg .pc-axis[data-axis="final"]');
           const box = axis.querySelector('line').getBoundingClientRect();
           const at = y => ({clientY: y, clientX: box.left, bubbles: true});
           axis.querySelector('.pc-hit').dispatchEvent(new PointerEvent('pointerdown', at(box.top + 1)));
           window.dispatchEvent(new PointerEvent('pointermove', at(box.top + box.height / 2)));
           window.dispatchEvent(new PointerEvent('pointerup', at(box.top + box.height / 2)));
           return 0;)");
  double lo = 1e300, hi = -1e300;
  for (const auto& row : configs) lo = std::min(lo, row["final_median"].get<double>()), hi = std::max(hi, row["final_median"].get<double>());
  std::set<std::string> upper;
  for (const auto& row : configs)
    if (row["final_median"].get<double>() >= (lo + hi) / 2) upper.insert(row["configuration"]);
  rows = shown_rows(b);
  std::set<std::string> brushed;
  for (const auto& r : rows) brushed.insert(r["configuration"]);
  CHECK(brushed == upper);
  CHECK_FALSE(upper.empty());
  CHECK(b.run("return document.querySelectorAll('#parallel-svg polyline.pc-out').length;") == 4 - upper.size());
  CHECK(b.run("return document.querySelectorAll('#parallel-svg .pc-brush').length;") == 1);
  b.run(R"(const hit = document.querySelector('#parallel-svg .pc-axis[data-axis="final"] .pc-hit');
           const y = hit.getBoundingClientRect().top + 10;
           hit.dispatchEvent(new PointerEvent('pointerdown', {clientY: y, bubbles: true}));
           window.dispatchEvent(new PointerEvent('pointerup', {clientY: y, bubbles: true}));
           return 0;)");
  CHECK(shown_rows(b).size() == 4);  // a click clears the brush
  // The configuration -> its runs -> a job page, which links back to its configuration.
  const std::string some = rows[0]["configuration"];
  REQUIRE(b.run(click("#configurations tr[data-configuration=\"" + some + "\"] td[data-field=id] a")) == true);
  REQUIRE(b.wait_for("document.body.dataset.page === 'configuration' && document.querySelectorAll('.rung-runs tr[data-job]').length === 3"));
  REQUIRE(b.run(click(".rung-runs tr[data-job] a")) == true);
  REQUIRE(b.wait_for("document.body.dataset.page === 'job' && document.body.dataset.ready === '1'"));
  CHECK(b.run("return location.hash.startsWith('#/job/');") == true);
  REQUIRE(b.wait_for("document.querySelector('#job-configuration')"));
  REQUIRE(b.run(click("#job-configuration")) == true);
  CHECK(b.wait_for("document.body.dataset.page === 'configuration' && document.querySelector('h1').textContent.includes(" +
                   json(some).dump() + ")"));

  // A halving search whose three configurations tie at rung 0 (sleep_ms leaves the returns alone): the standings
  // rank as `sprout query search` does, one row per configuration, ties flagged; the runs table folds the winner's
  // rung continuations into its row.
  json race = dummy_sweep("race", 2, 0, 8);
  race["grid"] = json::array({{{"name", "race"},
                               {"axes", {{"algorithm.params.sleep_ms", {1, 2, 3}}}},
                               {"halving", {{"rungs", {2, 4, 8}}, {"keep", 0.34}, {"seeds", {1, 2, 2}}}}}});
  run_sweep(c, race);
  const json query = cli_json(c, {"query", "--db", c.db(), "--json", "search", "--sweep", "race"});
  REQUIRE(query.size() == 3);
  b.go(url + "#/sweep/race");
  REQUIRE(page_ready(b));
  REQUIRE(b.wait_for("document.querySelectorAll('#search tbody tr[data-configuration]').length === 3"));
  CHECK(b.run("return document.querySelector('#search').parentElement.querySelector('.csv-button') !== null;") == true);
  const std::string standings_csv = b.run("return Sprout.tableCsv(document.querySelector('#search'));");
  CHECK(std::count(standings_csv.begin(), standings_csv.end(), '\n') == 1 + 3);
  CHECK(b.wait_for("document.querySelectorAll('#configurations tbody tr[data-configuration]').length === 3"));
  const json standings = b.run("return [...document.querySelectorAll('#search tbody tr')].map(tr => ({id: tr.dataset.configuration,"
                               "rank: tr.querySelector('[data-field=rank]').textContent, tie: !!tr.querySelector('.tie'),"
                               "winner: tr.classList.contains('winner'), link: tr.querySelector('[data-field=configuration] a').getAttribute('href')}));");
  INFO(standings.dump() << "\n" << query.dump());
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(standings[i]["id"] == query[i]["configuration"]);
    CHECK(standings[i]["rank"].get<std::string>().rfind(std::to_string(query[i]["rank"].get<int>()), 0) == 0);
    CHECK(standings[i]["tie"] == !query[i]["tied_with"].is_null());
    CHECK(standings[i]["winner"] == (query[i]["state"] == "finished"));
    CHECK(standings[i]["link"] == "#/configuration/" + query[i]["configuration"].get<std::string>() + "?sweep=race");
  }
  CHECK(std::count_if(query.begin(), query.end(), [](const json& r) { return !r["tied_with"].is_null(); }) == 2);
  // The rung plot: one line per configuration, the stopped ones dimmed.
  const json lines = b.run("return [...document.querySelectorAll('#rung-plot .rp-line')].map(l => ({id: l.dataset.configuration,"
                           "stopped: l.classList.contains('rp-stopped'), opacity: Number(getComputedStyle(l).strokeOpacity),"
                           "points: l.tagName === 'polyline' ? l.getAttribute('points').trim().split(/\\s+/).length : 1}));");
  INFO(lines.dump());
  REQUIRE(lines.size() == 3);
  for (const auto& l : lines) {
    const auto row = std::find_if(query.begin(), query.end(), [&](const json& r) { return r["configuration"] == l["id"]; });
    REQUIRE(row != query.end());
    CHECK(l["stopped"] == ((*row)["state"] == "stopped"));
    if (l["stopped"] == true) CHECK(l["opacity"].get<double>() < 0.5);
    else CHECK(l["points"] == 3);  // the finisher's score at each of the three rungs
  }
  // "Compare in a figure" shows the finished configuration at its highest rung (its 8-episode curve).
  const std::string compare = b.run("return document.querySelector('#compare').getAttribute('href');");
  const json best = cli_json(c, {"query", "--db", c.db(), "--json", "best", "--sweep", "race", "--top", "9"});
  std::string top_rung;
  for (const auto& r : best)
    if (r["rung"] == 2) top_rung = r["configuration"];
  REQUIRE_FALSE(top_rung.empty());
  CHECK(compare == "#/figure/race?view=paper&configs=" + top_rung);
  maybe_screenshot(b, "test-search");
  dash.kill(SIGTERM);
  CHECK(dash.wait_exit(10s) == 0);
}
