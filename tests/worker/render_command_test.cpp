// `sprout-worker env render`: a well-formed SVG with the bodies of every drawn frame.
#include <catch2/catch.hpp>

#include <regex>

#include "worker_exe.hpp"

using nlohmann::json;
using namespace sprout::worker_test;

namespace {

int count(const std::string& text, const std::string& needle) {
  int n = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + needle.size())) ++n;
  return n;
}

// Every element opened is closed, in order (the SVG here has no comments, CDATA or entities but &amp; etc.).
bool well_formed(const std::string& svg) {
  std::vector<std::string> open;
  const std::regex tag(R"(<(/?)([a-zA-Z][a-zA-Z0-9]*)[^>]*?(/?)>)");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), tag); it != std::sregex_iterator(); ++it) {
    const auto& m = *it;
    if (m[3] == "/") continue;
    if (m[1] == "/") {
      if (open.empty() || open.back() != m[2]) return false;
      open.pop_back();
    } else {
      open.push_back(m[2]);
    }
  }
  return open.empty() && svg.find("<?xml") == 0 && count(svg, "<svg") == 1;
}

}  // namespace

TEST_CASE("env render draws every frame of a half_cheetah rollout as an SVG", "[worker]") {
  TempDir dir;
  const Run r = run_worker(dir, {"env", "render", "--env", "half_cheetah", "--actions", "const:0.3", "--steps", "20",
                                 "--every", "5", "--out", "cheetah.svg"});
  REQUIRE(r.exit_code == 0);
  const std::string svg = read_file(dir.file("cheetah.svg"));
  CHECK(well_formed(svg));
  const int frames = count(svg, "<g class=\"frame\"");
  CHECK(frames == 5);  // steps 0, 5, 10, 15, 20
  CHECK(count(svg, "<g class=\"panel\">") == frames);
  CHECK(count(svg, "class=\"shape\"") >= 2 * 8 * frames);  // 8 capsules per frame, in the overview and a panel
  CHECK_THAT(svg, Catch::Contains("half_cheetah: 20 steps, return"));
  CHECK_THAT(r.out, Catch::Contains("cheetah.svg") && Catch::Contains("5 frames"));
  CHECK(r.lines().size() == 2);  // the SVG line and the PNG line (written, or why not)
}

TEST_CASE("env render draws a saved actor of a result, and humanoid spheres", "[worker]") {
  TempDir dir;
  json job = json::parse(read_file(std::string(SPROUT_SOURCE_DIR) + "/examples/jobs/quick-nfac.json"));
  job["env"] = {{"name", "half_cheetah"}, {"params", {{"max_steps", 20}}}};
  job["budget"]["learning_episodes"] = 2;
  write_file(dir.file("job.json"), job.dump());
  REQUIRE(run_worker(dir, {"run", "job.json", "--out", "result.json", "--quiet"}).exit_code == 0);
  const Run r = run_worker(dir, {"env", "render", "--result", "result.json", "--policy", "final", "--out", "actor.svg"});
  REQUIRE(r.exit_code == 0);
  const std::string svg = read_file(dir.file("actor.svg"));
  CHECK(well_formed(svg));
  CHECK_THAT(svg, Catch::Contains("final actor"));
  CHECK(count(svg, "<g class=\"frame\"") >= 2);

  const Run h = run_worker(dir, {"env", "render", "--env", "humanoid", "--actions", "zero", "--steps", "4", "--out", "h.svg"});
  REQUIRE(h.exit_code == 0);
  const std::string hsvg = read_file(dir.file("h.svg"));
  CHECK(well_formed(hsvg));
  CHECK(count(hsvg, "<circle class=\"shape\"") >= 5 * 2);  // the head and hands at least, per frame

  const Run both = run_worker(dir, {"env", "render", "--env", "humanoid", "--actions", "zero", "--result", "result.json",
                                    "--out", "x.svg"});
  CHECK(both.exit_code == 2);
  const Run none = run_worker(dir, {"env", "render", "--env", "humanoid", "--out", "x.svg"});
  CHECK(none.exit_code == 2);
  CHECK_THAT(none.err, Catch::Contains("--actions"));
}
