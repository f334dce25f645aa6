// The job page in a real browser against a real coordinator (`sprout serve --http`) and worker: a running job's
// curve from its heartbeats before its result, then the stored one; a finished Half-Cheetah job's gait strip drawn
// by sprout-worker; and the attempts in words. SPROUT_SCREENSHOTS=DIR saves the page (docs/dashboard/job.png, and
// job-live.png while the job runs).
#include <cstdlib>
#include <regex>

#include <catch2/catch.hpp>

#include "dashboard/browser_fixture.hpp"
#include "fixtures/cluster_fixture.hpp"

using namespace sprout;
using namespace sprout::cluster_test;
using namespace sprout::browser_test;
using nlohmann::json;

namespace {
std::string one_job(const Cluster& c, const std::string& where) {
  auto store = store::Store::open_read_only(c.db());
  auto q = store.database().query("SELECT id FROM jobs WHERE " + where);
  REQUIRE(q->step());
  return q->column_text(0);
}
}  // namespace

TEST_CASE("in a real browser a running job's page draws its live curve and a finished one its gait strip",
          "[browser]") {
  SPROUT_SKIP_WITHOUT_BROWSER();
  Cluster c;
  c.start_coordinator({"--http", "127.0.0.1:0"});
  std::smatch m;
  const std::string log = c.coordinator().log();
  REQUIRE(std::regex_search(log, m, std::regex("dashboard at (http://127\\.0\\.0\\.1:[0-9]+/)")));
  const std::string url = m[1];
  // A dummy job of 40 episodes of 300 ms, and a short real Half-Cheetah job.
  c.submit(dummy_sweep("slow", 1, 300, 40));
  c.submit({{"name", "cheetah"},
            {"base", {{"env", {{"name", "half_cheetah"}, {"params", {{"max_steps", 60}}}}},
                      {"algorithm", {{"name", "nfac"}}},
                      {"budget", {{"learning_episodes", 3}, {"test_episodes", 1}}}}},
            {"seeds", 1},
            {"grid", json::array({{{"name", "nfac"}}})}});
  c.start_worker("w1", 2);
  const auto leased = [&] {
    return c.count("SELECT COUNT(*) FROM jobs WHERE state = 'leased' AND env = 'dummy'") == 1;
  };
  REQUIRE(eventually(leased, 30s));
  const std::string slow = one_job(c, "env = 'dummy'");

  Browser b(1280, 2000);  // the whole page, the gait strip too
  b.go(url + "#/job/" + slow);
  REQUIRE(b.wait_for("document.body.dataset.ready === '1'"));
  // Before the result: the heartbeats' points, said to be live, drawn on the chart.
  REQUIRE(b.wait_for("!document.querySelector('#live-note').hidden", 20s));
  CHECK(b.run("return document.querySelector('#live-note').textContent;").get<std::string>().find("heartbeats") !=
        std::string::npos);
  CHECK(b.wait_for("document.querySelector('#job-chart canvas') !== null"));
  CHECK(b.run("return document.body.innerText.includes('No learning episode recorded yet');") == false);
  if (const char* dir = std::getenv("SPROUT_SCREENSHOTS")) b.screenshot(std::string(dir) + "/job-live.png");
  CHECK_FALSE(c.finished("slow"));
  CHECK(b.run("return document.querySelector('[data-field=attempts]').textContent;") ==
        "none (no lease expired, no failure)");
  // After it: the stored curve, no live note.
  REQUIRE(eventually([&] { return c.finished("slow"); }, 60s));
  CHECK(b.wait_for("document.querySelector('#live-note').hidden", 10s));
  CHECK(b.wait_for("document.querySelector('#gait-image') !== null"));

  // The Half-Cheetah job's strip: an SVG image the browser decoded, for the best and then the final policy.
  REQUIRE(eventually([&] { return c.finished("cheetah"); }, 60s));
  const std::string cheetah = one_job(c, "env = 'half_cheetah'");
  b.go(url + "#/job/" + cheetah);
  REQUIRE(b.wait_for("document.body.dataset.ready === '1'"));
  const std::string drawn = "(() => { const i = document.querySelector('#gait-image');"
                            " return i && i.complete && i.naturalWidth > 0 && i.src.includes('policy=";
  REQUIRE(b.wait_for(drawn + "best'); })()", 60s));
  CHECK(b.run("return document.querySelector('.gait-toggle button.active').dataset.policy;") == "best");
  if (const char* dir = std::getenv("SPROUT_SCREENSHOTS")) b.screenshot(std::string(dir) + "/job.png");
  b.run("document.querySelector('.gait-toggle button[data-policy=final]').click(); return 0;");
  CHECK(b.wait_for(drawn + "final'); })()", 60s));
}
