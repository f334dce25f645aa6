// Figures from hand-built configurations: grouping and legends, the CSV and JSON shapes, and an SVG that is
// well-formed XML with one median path and one band per configuration.
#include <catch2/catch.hpp>

#include <regex>
#include <sstream>

#include <nlohmann/json.hpp>

#include "sprout/report/figure.hpp"

using namespace sprout::report;

namespace {

Configuration config(const std::string& id, const std::string& algorithm, const std::string& method,
                     int seeds, int diverged = 0) {
  Configuration c;
  c.id = id;
  c.env = "half_cheetah";
  c.algorithm = algorithm;
  c.method = method;
  c.plan = method == "none" ? "" : "[][ankles][knees]";
  c.label = method == "none" ? "" : "plan=" + c.plan;
  c.spec = {{"env", {{"name", c.env}}}, {"algorithm", {{"name", algorithm}}}, {"transfer", {{"method", method}}}};
  c.episodes = 5;
  for (int s = 0; s < seeds; ++s) {
    Run r;
    r.seed = s;
    r.job_id = id + std::to_string(s);
    r.state = s < diverged ? RunState::diverged : RunState::completed;
    r.build_id = "b";
    for (int e = 0; e < 5; ++e) {
      r.test.push_back(s + e * (method == "none" ? 1.0 : 2.0));
      r.train.push_back(e);
    }
    if (method != "none") r.transfers = {2};
    c.runs.push_back(r);
  }
  return c;
}

// A minimal XML well-formedness check: tags nest and close, attributes are quoted, text has no raw '<' and
// every '&' starts an entity.
bool well_formed(const std::string& xml, std::string& why) {
  std::vector<std::string> open;
  std::size_t i = 0;
  const std::regex tag(R"(^<(/?)([A-Za-z][A-Za-z0-9_:-]*)((?:\s+[A-Za-z_:][A-Za-z0-9_:.-]*="[^"<]*")*)\s*(/?)>)");
  while (i < xml.size()) {
    if (xml[i] == '<') {
      if (xml.compare(i, 5, "<?xml") == 0) {
        i = xml.find("?>", i) + 2;
        continue;
      }
      std::smatch m;
      const std::string rest = xml.substr(i, std::min<std::size_t>(xml.size() - i, 200000));
      if (!std::regex_search(rest, m, tag)) return why = "bad tag at " + std::to_string(i), false;
      if (m[1] == "/") {
        if (open.empty() || open.back() != m[2]) return why = "unbalanced </" + m[2].str() + ">", false;
        open.pop_back();
      } else if (m[4] != "/") {
        open.push_back(m[2]);
      }
      i += static_cast<std::size_t>(m.length(0));
    } else {
      if (xml[i] == '&' && !std::regex_search(xml.substr(i, 8), std::regex("^&(amp|lt|gt|quot|apos);")))
        return why = "raw & at " + std::to_string(i), false;
      ++i;
    }
  }
  if (!open.empty()) return why = "unclosed <" + open.back() + ">", false;
  return true;
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("configurations are grouped into figures with the paper's legends", "[report]") {
  const auto figures = make_figures({config("aaaa", "ddpg", "none", 3), config("bbbb", "ddpg", "ewc", 4, 1),
                                     config("cccc", "nfac", "initialization", 2)},
                                    FigureOptions{});
  REQUIRE(figures.size() == 2);
  CHECK(figures[0].name == "half_cheetah-ddpg");
  CHECK(figures[0].title == "Half-Cheetah, DDPG");
  REQUIRE(figures[0].series.size() == 2);
  CHECK(figures[0].series[0].legend == "no DL (n = 3)");
  CHECK(figures[0].series[1].legend == "DL + EWC (n = 4, 1 diverged)");
  CHECK(figures[1].series[0].legend == "DL + initialization (n = 2)");
  // Two series of one method that nothing else tells apart: by their configuration id.
  const auto two = make_figures({config("aaaa", "ddpg", "ewc", 1), config("bbbb", "ddpg", "ewc", 1)}, {});
  REQUIRE(two.size() == 1);
  CHECK(two[0].series[0].legend == "DL + EWC, aaaa (n = 1)");
  CHECK(two[0].series[1].legend == "DL + EWC, bbbb (n = 1)");
  // No keys: one figure of everything.
  FigureOptions all;
  all.group_by.clear();
  CHECK(make_figures({config("a", "ddpg", "none", 1), config("b", "nfac", "none", 1)}, all).size() == 1);
}

TEST_CASE("series of one method are labelled by their block and the axis values that differ", "[report]") {
  auto with = [](const std::string& id, const std::string& method, const std::string& block, const std::string& label) {
    Configuration c = config(id, "nfac", method, 2);
    c.block = block;
    c.label = label;
    return c;
  };
  // Blocks without axes (a sweep of experiments): the block names each one; a method alone keeps its bare legend.
  auto figures = make_figures({with("a1", "initialization", "E5-bn-reset", ""),
                               with("a2", "initialization", "fixed", ""), with("a3", "none", "no-dl", "")}, {});
  REQUIRE(figures.size() == 1);
  CHECK(figures[0].series[0].legend == "DL + initialization, E5-bn-reset (n = 2)");
  CHECK(figures[0].series[0].distinction == "E5-bn-reset");
  CHECK(figures[0].series[1].legend == "DL + initialization, fixed (n = 2)");
  CHECK(figures[0].series[2].legend == "no DL (n = 2)");
  // One block, axes: only the values that differ, by the last part of their key; the shared ones are left out.
  figures = make_figures({with("b1", "ewc", "dl", "algorithm.params.tau=0.01 development.trigger.wi=20 plan=[][knees]"),
                          with("b2", "ewc", "dl", "algorithm.params.tau=0.01 development.trigger.wi=50 plan=[][knees]"),
                          with("b3", "ewc", "dl", "algorithm.params.tau=0.01 development.trigger.wi=50 plan=[knees]")},
                         {});
  REQUIRE(figures.at(0).series.size() == 3);
  CHECK(figures[0].series[0].legend == "DL + EWC, wi=20 plan=[][knees] (n = 2)");
  CHECK(figures[0].series[1].legend == "DL + EWC, wi=50 plan=[][knees] (n = 2)");
  CHECK(figures[0].series[2].legend == "DL + EWC, wi=50 plan=[knees] (n = 2)");
  // Two keys with one last part keep their whole key; blocks and axes both differ: both.
  figures = make_figures({with("c1", "ewc", "x", "a.beta=1 b.beta=2"), with("c2", "ewc", "y", "a.beta=1 b.beta=3"),
                          with("c3", "ewc", "y", "a.beta=2 b.beta=3")}, {});
  CHECK(figures[0].series[0].legend == "DL + EWC, x, a.beta=1 b.beta=2 (n = 2)");
  CHECK(figures[0].series[2].legend == "DL + EWC, y, a.beta=2 b.beta=3 (n = 2)");
  using Values = std::vector<std::pair<std::string, std::string>>;
  CHECK(axis_values("k=[1, 2] plan=[]") == Values{{"k", "[1, 2]"}, {"plan", "[]"}});
}

TEST_CASE("the CSV has a header and one row per series and episode, and the JSON holds the statistics", "[report]") {
  const auto figures = make_figures({config("aaaa", "ddpg", "none", 3), config("bbbb", "ddpg", "ewc", 4, 1)}, {});
  const std::string csv = figure_csv(figures.at(0));
  std::istringstream lines(csv);
  std::string header, line;
  std::getline(lines, header);
  CHECK(header == "figure,series,configuration,method,plan,episode,n,median,q1,q3,mean,min,max");
  int rows = 0;
  while (std::getline(lines, line)) ++rows;
  CHECK(rows == 2 * 5);
  CHECK(csv.find("\"no DL (n = 3)\",aaaa,none,\"\",4,3,5,") != std::string::npos);  // best of seed 1 at e=4: 5

  const auto j = nlohmann::json::parse(figure_json(figures[0]));
  CHECK(j["figure"] == "half_cheetah-ddpg");
  CHECK(j["metric"] == "best");
  REQUIRE(j["series"].size() == 2);
  const auto& ewc = j["series"][1];
  CHECK(ewc["runs"]["used"] == 4);
  CHECK(ewc["runs"]["diverged"] == 1);
  CHECK(ewc["diverged"].size() == 1);
  CHECK(ewc["median"].size() == 5);
  CHECK(ewc["transfers"][0]["mean"] == 2.0);
  CHECK(ewc["transfers"][0]["reached"] == 4);
  CHECK(ewc["n"] == std::vector<int>{4, 4, 4, 4, 4});
}

TEST_CASE("the SVG is well-formed with one median path and one band per configuration", "[report]") {
  auto figures = make_figures({config("aaaa", "ddpg", "none", 3), config("bbbb", "ddpg", "ewc", 4),
                               config("cccc", "ddpg", "initialization", 2)},
                              {});
  figures[0].title = "A & B <test>";  // text must be escaped
  const std::string svg = figure_svg(figures.at(0));
  std::string why;
  CHECK(well_formed(svg, why));
  INFO(why);
  CHECK(count(svg, "class=\"median\"") == 3);
  CHECK(count(svg, "class=\"band\"") == 3);
  for (const char* id : {"aaaa", "bbbb", "cccc"}) {
    CHECK(count(svg, std::string("class=\"median\" data-configuration=\"") + id + "\"") == 1);
    CHECK(count(svg, std::string("class=\"band\" data-configuration=\"") + id + "\"") == 1);
  }
  CHECK(count(svg, "class=\"transfer\"") == 2);  // the two DL series, one transfer each
  CHECK(count(svg, "class=\"legend\"") == 3);
  CHECK(svg.find("A &amp; B &lt;test&gt;") != std::string::npos);
  CHECK(svg.find("learning episode") != std::string::npos);
  CHECK(svg.find("best discounted test return so far") != std::string::npos);
}

TEST_CASE("the checker used above rejects broken XML", "[report]") {
  std::string why;
  CHECK_FALSE(well_formed("<svg><path d=\"M0,0\"></svg>", why));
  CHECK_FALSE(well_formed("<svg>a & b</svg>", why));
  CHECK(well_formed("<svg><path d=\"M0,0\"/><text>a &amp; b</text></svg>", why));
}

TEST_CASE("close transfer labels go to separate rows and notes go under the legend", "[report]") {
  // Both DL series transfer at episode 2: their labels would sit on each other.
  auto figures = make_figures({config("aaaa", "ddpg", "none", 3, 1), config("bbbb", "ddpg", "ewc", 4),
                               config("cccc", "ddpg", "initialization", 2)},
                              {});
  const std::string svg = figure_svg(figures.at(0));
  const std::regex label(R"re(<text x="([0-9.]+)" y="([0-9.]+)" text-anchor="middle" font-size="11"[^>]*>T1</text>)re");
  std::vector<std::pair<std::string, std::string>> at;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), label); it != std::sregex_iterator(); ++it)
    at.emplace_back((*it)[1], (*it)[2]);
  REQUIRE(at.size() == 2);
  CHECK(at[0].first == at[1].first);    // the same episode
  CHECK(at[0].second != at[1].second);  // different rows
  // The diverged run is noted under the legend, not on the subtitle line, whose length is fixed.
  CHECK(count(svg, "class=\"note\"") == 1);
  CHECK(svg.find("1 diverged run(s) keep their last value") > svg.find("class=\"legend\""));
}
