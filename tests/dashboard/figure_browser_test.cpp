// The figure page in a real browser (headless Chromium through ChromeDriver) over `sprout dashboard` on a database
// `sprout run` made (figure_fixture.hpp): one chart per env × algorithm, each listing only its series with legends
// that name what tells them apart, T1 labels on the transfer lines, no entry for a configuration without a run,
// smoothing and the y clip kept in the URL across a reload, and a downloaded CSV equal to `sprout figure`'s.
#include <cstdlib>
#include <regex>
#include <set>

#include <catch2/catch.hpp>

#include "dashboard/browser_fixture.hpp"
#include "dashboard/figure_fixture.hpp"

using namespace sprout;
using namespace sprout::cluster_test;
using namespace sprout::browser_test;
using nlohmann::json;

namespace {

struct Dashboard {
  figure_test::FigureDb& d = figure_test::figure_db();
  Process process{{SPROUT_CLI_EXE, "dashboard", "--db", d.db, "--http", "127.0.0.1:0"},
                  d.dir.file("dashboard-" + std::to_string(std::rand()) + ".log")};
  std::string url;
  Dashboard() {
    std::smatch m;
    std::string log;
    const std::regex served("dashboard at (http://[^ \n]+)");
    REQUIRE(eventually([&] { log = process.log(); return std::regex_search(log, m, served); }, 10s));
    url = m[1];
  }
};

// Each chart as the page shows it: its name, and per legend entry its configuration, text and tooltip.
json shown_charts(Browser& b) {
  return b.run(R"(
    return [...document.querySelectorAll('#figure .figure-chart')].map(c => ({
      name: c.dataset.figure, title: c.querySelector('h2').textContent,
      entries: [...c.querySelectorAll('.legend li')].map(li => ({id: li.dataset.configuration,
        text: li.querySelector('.legend-text').textContent, title: li.title}))}));)");
}

}  // namespace

TEST_CASE("in a real browser the figure page draws one chart per env and algorithm with legends that name each series", "[dashboard][browser]") {
  SPROUT_SKIP_WITHOUT_BROWSER();
  Dashboard dash;
  auto& d = dash.d;
  Browser b(1280, 1500);
  b.go(dash.url + "#/figure/multi?view=paper");
  REQUIRE(page_ready(b));
  REQUIRE(b.wait_for("window.sproutFigure && window.sproutFigure.charts.length === 2"));
  const json charts = shown_charts(b);
  INFO(charts.dump(1));
  REQUIRE(charts.size() == 2);
  std::set<std::string> listed;
  for (const auto& chart : charts) {
    const std::string algorithm = chart["name"] == "dummy-ddpg" ? "ddpg" : "dummy";
    std::set<std::string> texts;
    for (const auto& e : chart["entries"]) {
      const std::string id = e["id"], text = e["text"], block = d.block_of.at(id);
      CHECK(d.algorithm_of.at(id) == algorithm);  // a chart lists only its own algorithm's series
      CHECK(texts.insert(text).second);           // and no two alike
      listed.insert(id);
      // The legend names what sets the series apart among those shown, and the tooltip the whole configuration.
      if (block == "dl-early" || block == "dl-late") CHECK(text == "DL + EWC, " + block + " (n = 3)");
      if (block == "no-dl") CHECK(text == "no DL (n = 3)");
      if (block == "steps") CHECK(text.find("steps=" + std::to_string(d.steps_of.at(id))) != std::string::npos);
      CHECK(e["title"].get<std::string>().find("block: " + block) != std::string::npos);
      CHECK(e["title"].get<std::string>().find(id) != std::string::npos);
    }
  }
  CHECK(listed.size() == 5);
  // The configuration without a finished run is in no legend, and said so below the charts.
  CHECK_FALSE(listed.count(d.config("broken")));
  CHECK(b.run("return document.querySelector('.unlisted').textContent;").get<std::string>().find("broken") !=
        std::string::npos);
  // T1 on each DL series' transfer line, in its colour; none on the series without DL.
  const json labels = b.run(R"(
    const c = window.sproutFigure.charts.find(c => c.name === 'dummy-ddpg');
    return c.transferLabels.map(t => ({text: t.text, id: t.id, episode: t.episode,
      same: t.color === c.series.find(s => s.id === t.id).color}));)");
  INFO(labels.dump());
  REQUIRE(labels.size() == 2);
  std::set<std::string> labelled;
  for (const auto& l : labels) {
    CHECK(l["text"] == "T1");
    CHECK(l["same"] == true);
    labelled.insert(d.block_of.at(l["id"]));
    CHECK(l["episode"] == (d.block_of.at(l["id"]) == "dl-early" ? 4 : 7));
  }
  CHECK(labelled == std::set<std::string>{"dl-early", "dl-late"});
  // At most 3 series: every band, at the page's alpha.
  CHECK(b.run("return window.sproutFigure.charts.find(c => c.name === 'dummy-ddpg').bands;") ==
        json::array({0.15, 0.15, 0.15}));
  // The series table's CSV: a header and one line per series, the page's legend texts in it.
  const std::string csv = b.run("return Sprout.tableCsv(document.querySelector('#figure-series'));");
  const auto records = parse_csv(csv);
  REQUIRE(records.size() == 1 + 6);
  CHECK(records[0][1] == "series");
  CHECK(csv.find("\"DL + EWC, dl-early (n = 3)\"") != std::string::npos);

  // Two picked configurations of two algorithms: two charts of one series each.
  b.go(dash.url + "#/figure/multi?view=paper&configs=" + d.config("dl-early") + "," + d.config("steps", 30));
  REQUIRE(page_ready(b));
  REQUIRE(b.wait_for("window.sproutFigure && window.sproutFigure.charts.length === 2 && "
                     "window.sproutFigure.charts.every(c => c.series.length === 1)"));
  const json two = shown_charts(b);
  CHECK(two[0]["entries"][0]["text"] == "DL + EWC (n = 3)");
  CHECK(two[1]["entries"][0]["text"] == "no DL (n = 3)");
}

TEST_CASE("in a real browser the figure page keeps smoothing and the y clip in its URL and downloads sprout figure's CSV", "[dashboard][browser]") {
  SPROUT_SKIP_WITHOUT_BROWSER();
  Dashboard dash;
  auto& d = dash.d;
  Browser b;
  const std::string configs = d.config("dl-early") + "," + d.config("no-dl") + "," + d.config("dl-late");
  const std::string page = dash.url + "#/figure/multi?view=episode&configs=" + configs;
  b.go(page);
  REQUIRE(page_ready(b));
  REQUIRE(b.wait_for("window.sproutFigure && window.sproutFigure.charts.length === 1"));
  const json raw = b.run("const c = window.sproutFigure.chart; return [c.getValue(6, 1), c.yAxisRange()];");
  // Set smoothing and the clip as a user does; the URL follows.
  b.run("const s = document.querySelector('#smooth'); s.value = '0.8'; s.dispatchEvent(new Event('input'));"
        "const c = document.querySelector('#clip'); c.value = '0.05'; c.dispatchEvent(new Event('change')); return 0;");
  const std::string hash = b.run("return location.hash;");
  CHECK(hash.find("smooth=0.8") != std::string::npos);
  CHECK(hash.find("clip=0.05") != std::string::npos);
  // A reload from that URL shows the same view: the controls set, the medians smoothed, the y range clipped.
  b.run("location.reload(); return 0;");
  REQUIRE(page_ready(b));
  REQUIRE(b.wait_for("window.sproutFigure && window.sproutFigure.charts.length === 1"));
  CHECK(b.run("return document.querySelector('#smooth').value;") == "0.8");
  CHECK(b.run("return document.querySelector('#clip').value;") == "0.05");
  CHECK(b.run("return [window.sproutFigure.smooth, window.sproutFigure.clip];") == json::array({0.8, 0.05}));
  const json shown = b.run("const c = window.sproutFigure.chart; return [c.getValue(6, 1), c.yAxisRange()];");
  INFO(raw.dump() << " -> " << shown.dump());
  CHECK(shown[0][1].get<double>() != raw[0][1].get<double>());  // the median at episode 6, smoothed
  CHECK(shown[1][1].get<double>() - shown[1][0].get<double>() <= raw[1][1].get<double>() - raw[1][0].get<double>());
  CHECK(b.run("return location.hash;") == hash);
  // Bands off, from the URL too.
  b.go(page + "&bands=none");
  REQUIRE(page_ready(b));
  REQUIRE(b.wait_for("window.sproutFigure && window.sproutFigure.charts.length === 1"));
  CHECK(b.run("return window.sproutFigure.charts[0].bands;") == json::array({0, 0, 0}));
  CHECK(b.run("return document.querySelector('#bands').value;") == "none");

  // The chart's CSV link gives what `sprout figure` writes for the same sweep, configurations and view.
  const std::string downloaded = b.run(
      "const a = document.querySelector('.figure-chart[data-figure=\"dummy-ddpg\"] a[data-download=csv]');"
      "return fetch(a.href).then(r => r.text());");
  const std::string out = d.dir.file("browser-cli-figures");
  const Output o = cli(d.dir, {"figure", "--db", d.db, "--sweep", "multi", "--metric", "test", "--configs", configs,
                               "--out", out, "--no-png"});
  INFO(o.err);
  REQUIRE(o.code == 0);
  CHECK(downloaded == slurp(out + "/dummy-ddpg.csv"));
  CHECK(downloaded.find("dl-early") != std::string::npos);
}
