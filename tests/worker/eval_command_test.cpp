// `sprout-worker run` then `sprout-worker eval`: the saved best actor replays its recorded test episode exactly.
#include <catch2/catch.hpp>

#include "worker_exe.hpp"

using nlohmann::json;
using namespace sprout::worker_test;

namespace {

// examples/jobs/quick-nfac.json with a budget small enough for a test, written into `dir`.
std::string quick_job(const TempDir& dir, int episodes) {
  json job = json::parse(read_file(std::string(SPROUT_SOURCE_DIR) + "/examples/jobs/quick-nfac.json"));
  job["budget"]["learning_episodes"] = episodes;
  write_file(dir.file("job.json"), job.dump());
  return dir.file("job.json");
}

// The first test episode with the highest discounted return (the one whose actor run_job kept as best).
std::size_t best_test(const json& result) {
  const json& disc = result["tests"]["discounted_return"];
  std::size_t best = 0;
  for (std::size_t i = 1; i < disc.size(); ++i)
    if (disc[i].get<double>() > disc[best].get<double>()) best = i;
  return best;
}

}  // namespace

TEST_CASE("eval of a run's best actor reproduces its recorded test return exactly", "[worker]") {
  TempDir dir;
  const std::string job = quick_job(dir, 25);
  const Run run = run_worker(dir, {"run", job, "--out", "result.json", "--quiet"});
  REQUIRE(run.exit_code == 0);
  const json result = json::parse(read_file(dir.file("result.json")));
  REQUIRE(result.contains("spec"));
  const std::size_t best = best_test(result);
  const double recorded_return = result["tests"]["return"][best].get<double>();
  const double recorded_disc = result["tests"]["discounted_return"][best].get<double>();

  const Run eval = run_worker(dir, {"eval", "result.json", "--policy", "best", "--episodes", "2", "--json"});
  REQUIRE(eval.exit_code == 0);
  const json e = json::parse(eval.out);
  REQUIRE(e["episodes"].size() == 2);
  CHECK(e["episodes"][0]["return"].get<double>() == recorded_return);
  CHECK(e["episodes"][0]["discounted_return"].get<double>() == recorded_disc);
  CHECK(e["episodes"][0]["steps"] == result["tests"]["steps"][best]);
  CHECK(e["episodes"][1]["return"].get<double>() == recorded_return);  // point_mass resets ignore the seed
  CHECK(e["reproduced"] == true);
  CHECK(e["recorded"]["episode"] == result["tests"]["episode"][best]);
  CHECK(e["actor_episode"] == result["best_actor"]["episode"]);
  CHECK(e["env"] == "point_mass");
  CHECK(e["mean"]["return"].get<double>() == recorded_return);
  CHECK(e["episodes"][0]["env_seed"] == e["recorded"]["env_seed"]);
  CHECK_THAT(e["seeds"].get<std::string>(), Catch::Contains("eval"));

  const Run final_eval = run_worker(dir, {"eval", "result.json", "--policy", "final", "--json"});
  REQUIRE(final_eval.exit_code == 0);
  const json f = json::parse(final_eval.out);
  CHECK(f["episodes"][0]["return"].get<double>() == result["tests"]["return"].back().get<double>());
  CHECK(f["reproduced"] == true);

  const Run text = run_worker(dir, {"eval", "result.json"});
  REQUIRE(text.exit_code == 0);
  CHECK_THAT(text.out, Catch::Contains("reproduced exactly") && Catch::Contains("env seeds"));
}

TEST_CASE("eval of a result without its spec needs the job file, and checks it is the right job", "[worker]") {
  TempDir dir;
  const std::string job = quick_job(dir, 5);
  REQUIRE(run_worker(dir, {"run", job, "--out", "result.json", "--quiet"}).exit_code == 0);
  json result = json::parse(read_file(dir.file("result.json")));
  result.erase("spec");
  write_file(dir.file("old.json"), result.dump());

  const Run no_job = run_worker(dir, {"eval", "old.json"});
  CHECK(no_job.exit_code == 2);
  CHECK_THAT(no_job.err, Catch::Contains("old.json") && Catch::Contains("--job"));

  const Run with_job = run_worker(dir, {"eval", "old.json", "--job", job, "--json"});
  REQUIRE(with_job.exit_code == 0);
  CHECK(json::parse(with_job.out)["reproduced"] == true);

  json other = json::parse(read_file(job));
  other["seed"] = 99;
  write_file(dir.file("other.json"), other.dump());
  const Run wrong = run_worker(dir, {"eval", "old.json", "--job", "other.json"});
  CHECK(wrong.exit_code == 2);
  CHECK_THAT(wrong.err, Catch::Contains("not the job of this result"));

  const Run missing = run_worker(dir, {"eval", "nothing.json"});
  CHECK(missing.exit_code == 2);
  CHECK_THAT(missing.err, Catch::Contains("nothing.json"));
  write_file(dir.file("garbage.json"), "{\"job_id\": ");
  const Run garbage = run_worker(dir, {"eval", "garbage.json"});
  CHECK(garbage.exit_code == 2);
  CHECK_THAT(garbage.err, Catch::Contains("garbage.json"));
}
