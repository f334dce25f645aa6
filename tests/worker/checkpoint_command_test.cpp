// `sprout-worker run --checkpoint-dir DIR --checkpoint-every K` and `--resume FILE`: the resumed result equals the
// uninterrupted one but for its wall time and the episode it resumed from; a checkpoint directory without an interval and a truncated checkpoint
// are input errors (exit 2) naming what is wrong.
#include <catch2/catch.hpp>

#include <filesystem>

#include "worker_exe.hpp"

using namespace sprout::worker_test;

namespace {
const char* kJob = R"({"env": {"name": "point_mass", "params": {"dims": 4, "max_steps": 30}},
  "algorithm": {"name": "ddpg", "params": {"warmup": 64}},
  "development": {"plan": [["dim0", "dim1"], ["dim2", "dim3"]], "trigger": {"kind": "fixed_episodes", "episodes": [5]}},
  "transfer": {"method": "ewc"}, "budget": {"learning_episodes": 8, "test_episodes": 1}})";

nlohmann::json result_without_wall_time(const std::string& path) {
  nlohmann::json j = nlohmann::json::parse(read_file(path));
  j.erase("wall_time_s");
  return j;
}
}  // namespace

TEST_CASE("sprout-worker run resumed from a checkpoint writes the uninterrupted result", "[worker]") {
  TempDir dir;
  write_file(dir.file("job.json"), kJob);
  REQUIRE(run_worker(dir, {"run", "job.json", "--out", "full.json", "--quiet"}).exit_code == 0);
  std::filesystem::create_directory(dir.file("ck"));
  const Run checkpointed =
      run_worker(dir, {"run", "job.json", "--out", "ck.json", "--quiet", "--checkpoint-dir", "ck", "--checkpoint-every", "3"});
  INFO(checkpointed.err);
  REQUIRE(checkpointed.exit_code == 0);
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir.file("ck"))) files.push_back(entry.path().string());
  REQUIRE(files.size() == 1);  // one per job, replaced (after episodes 3 and 6)
  CHECK(files[0].ends_with(".state"));
  const Run resumed = run_worker(dir, {"run", "job.json", "--out", "resumed.json", "--quiet", "--resume", files[0]});
  INFO(resumed.err);
  REQUIRE(resumed.exit_code == 0);
  nlohmann::json resumed_result = result_without_wall_time(dir.file("resumed.json"));
  CHECK(resumed_result["resumed_from"] == nlohmann::json::array({6}));  // the result says where it continued
  resumed_result.erase("resumed_from");
  CHECK(resumed_result == result_without_wall_time(dir.file("full.json")));
  CHECK(result_without_wall_time(dir.file("ck.json")) == result_without_wall_time(dir.file("full.json")));

  const std::string bytes = read_file(files[0]);
  write_file(dir.file("cut.state"), bytes.substr(0, bytes.size() / 2));
  const Run cut = run_worker(dir, {"run", "job.json", "--out", "cut.json", "--quiet", "--resume", "cut.state"});
  CHECK(cut.exit_code == 2);
  CHECK_THAT(cut.err, Catch::Contains("cut.state") && Catch::Contains("truncated"));
  CHECK_FALSE(std::filesystem::exists(dir.file("cut.json")));
}

TEST_CASE("sprout-worker run: a checkpoint directory without an interval is an input error", "[worker][input]") {
  TempDir dir;
  write_file(dir.file("job.json"), kJob);
  std::filesystem::create_directory(dir.file("ck"));
  const Run r = run_worker(dir, {"run", "job.json", "--out", "r.json", "--checkpoint-dir", "ck"});
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("--checkpoint-every"));
}
