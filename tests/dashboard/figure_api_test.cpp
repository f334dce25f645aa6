// The figure page's API over real loopback HTTP, on a database `sprout run` made: the series grouped into one
// figure per env × algorithm with legends that name what tells each apart, and the downloads equal byte for byte
// to the files `sprout figure` writes for the same sweep, configurations and view.
#include <catch2/catch.hpp>
#include <httplib.h>

#include "dashboard/figure_fixture.hpp"
#include "sprout/dashboard/api.hpp"
#include "sprout/dashboard/server.hpp"
#include "sprout/report/figure.hpp"

using namespace sprout;
using nlohmann::json;

namespace {

struct FigureServed {
  figure_test::FigureDb& d = figure_test::figure_db();
  std::shared_ptr<dashboard::Api> api = std::make_shared<dashboard::Api>(d.db, nullptr);
  dashboard::Server server{api, [] {
                             dashboard::ServerOptions o;
                             o.address = "127.0.0.1:0";
                             return o;
                           }()};
  httplib::Result get(const std::string& path) {
    httplib::Client c("127.0.0.1", server.port());
    auto res = c.Get(path.c_str());
    REQUIRE(res);
    return res;
  }
  json get_json(const std::string& path, int expected = 200) {
    auto res = get(path);
    INFO(path << ": " << res->body);
    CHECK(res->status == expected);
    return json::parse(res->body);
  }
};

// What `sprout figure` writes for the sweep `multi`: DIR/<figure>.<ext>.
std::string cli_file(figure_test::FigureDb& d, const std::vector<std::string>& extra, const std::string& file) {
  static int runs = 0;
  const std::string out = d.dir.file("cli-figures-" + std::to_string(++runs));
  std::vector<std::string> args = {"figure", "--db", d.db, "--sweep", "multi", "--out", out};
  args.insert(args.end(), extra.begin(), extra.end());
  const cluster_test::Output o = cluster_test::cli(d.dir, args);
  INFO(o.err);
  REQUIRE(o.code == 0);
  return cluster_test::slurp(out + "/" + file);
}

}  // namespace

TEST_CASE("dashboard API: the figure has one group per env and algorithm and names each series by what sets it apart", "[dashboard]") {
  FigureServed s;
  const json f = s.get_json("/api/figure?sweep=multi&view=paper");
  REQUIRE(f["figures"].size() == 2);
  std::map<std::string, json> by_name;
  for (const auto& g : f["figures"]) by_name[g["name"]] = g;
  REQUIRE(by_name.count("dummy-ddpg"));
  REQUIRE(by_name.count("dummy-dummy"));
  CHECK(by_name["dummy-ddpg"]["title"] == "dummy, DDPG");
  std::map<std::string, json> legend_of;  // by block (the dummy agent's: by steps)
  for (const auto& [name, g] : by_name) {
    std::set<std::string> legends;
    for (const auto& i : g["series"]) {
      const json& series = f["series"][i.get<std::size_t>()];
      INFO(series["legend"]);
      CHECK(series["algorithm"] == g["algorithm"]);  // each group holds only its own algorithm's series
      CHECK(series["algorithm"] == s.d.algorithm_of.at(series["id"]));
      CHECK(legends.insert(series["legend"]).second);  // no two alike
      const std::string block = s.d.block_of.at(series["id"]);
      legend_of[block == "steps" ? "steps=" + std::to_string(s.d.steps_of.at(series["id"])) : block] = series;
    }
  }
  CHECK(by_name["dummy-ddpg"]["series"].size() == 3);
  CHECK(legend_of["no-dl"]["legend"] == "no DL (n = 3)");  // alone with its method: nothing to add
  CHECK(legend_of["dl-early"]["legend"] == "DL + EWC, dl-early (n = 3)");
  CHECK(legend_of["dl-late"]["legend"] == "DL + EWC, dl-late (n = 3)");
  CHECK(legend_of["dl-early"]["transfers"][0]["median"] == 4);
  CHECK(legend_of["dl-late"]["transfers"][0]["median"] == 7);
  // The dummy agent's three: the block differs for the broken one, the axis value for the other two.
  CHECK(legend_of["steps=10"]["legend"] == "no DL, steps, steps=10 (n = 3)");
  CHECK(legend_of["steps=30"]["legend"] == "no DL, steps, steps=30 (n = 3)");
  CHECK(legend_of["steps=30"]["distinction"] == "steps, steps=30");
  CHECK(legend_of["broken"]["n"] == 0);
  CHECK(legend_of["broken"]["runs"]["failed"] == 1);
  // Picked configurations keep their group.
  const json picked =
      s.get_json("/api/figure?sweep=multi&configs=" + s.d.config("dl-early") + "," + s.d.config("steps"));
  CHECK(picked["figures"].size() == 2);
  CHECK(picked["series"][0]["legend"] == "DL + EWC (n = 3)");  // alone in its figure now
}

TEST_CASE("dashboard API: the CSV and SVG and PNG of a figure are the files sprout figure writes", "[dashboard]") {
  FigureServed s;
  auto& d = s.d;
  for (const std::string view : {"paper", "episode"}) {
    INFO(view);
    const std::vector<std::string> metric = {"--metric", view == "paper" ? "best" : "test", "--no-png"};
    auto res = s.get("/api/figure.csv?sweep=multi&view=" + view + "&figure=dummy-ddpg");
    CHECK(res->status == 200);
    CHECK(res->get_header_value("Content-Type").rfind("text/csv", 0) == 0);
    CHECK(res->get_header_value("Content-Disposition") == "attachment; filename=\"dummy-ddpg.csv\"");
    CHECK(res->body == cli_file(d, metric, "dummy-ddpg.csv"));
    res = s.get("/api/figure.svg?sweep=multi&view=" + view + "&figure=dummy-dummy");
    CHECK(res->get_header_value("Content-Type") == "image/svg+xml");
    CHECK(res->body == cli_file(d, metric, "dummy-dummy.svg"));
  }
  // Picked configurations, in the page's order: `sprout figure --configs`.
  const std::string configs = d.config("dl-late") + "," + d.config("no-dl").substr(0, 10);
  auto res = s.get("/api/figure.csv?sweep=multi&view=episode&configs=" + configs);  // one figure: no name needed
  CHECK(res->status == 200);
  const std::string picked = cli_file(d, {"--metric", "test", "--no-png", "--configs", configs}, "dummy-ddpg.csv");
  CHECK(res->body == picked);
  CHECK(picked.find("dl-late") == std::string::npos);  // alone with its method: "DL + EWC (n = 3)"
  CHECK(picked.find("\"DL + EWC (n = 3)\"") != std::string::npos);
  if (!report::png_converter().empty()) {
    res = s.get("/api/figure.png?sweep=multi&figure=dummy-ddpg");
    CHECK(res->status == 200);
    CHECK(res->get_header_value("Content-Type") == "image/png");
    CHECK(res->body.rfind("\x89PNG", 0) == 0);
    CHECK(res->get_header_value("Content-Disposition") == "attachment; filename=\"dummy-ddpg.png\"");
  }
  // Bad requests name the parameter, and what would do.
  const json two = s.get_json("/api/figure.csv?sweep=multi", 400);
  CHECK(two["error"].get<std::string>().find("parameter figure") != std::string::npos);
  for (const char* name : {"dummy-ddpg", "dummy-dummy"}) CHECK(two["error"].get<std::string>().find(name) != std::string::npos);
  CHECK(s.get_json("/api/figure.svg?sweep=multi&figure=nope", 400)["error"].get<std::string>().find("nope") !=
        std::string::npos);
  CHECK(s.get_json("/api/figure.txt?sweep=multi", 404)["error"].get<std::string>().find("csv, svg or png") != std::string::npos);
  CHECK(s.get_json("/api/figure.csv?sweep=multi&view=best", 400)["error"].get<std::string>().find("view") != std::string::npos);
  CHECK(s.get_json("/api/figure.csv?sweep=nope", 404).contains("error"));
}
