// Checkpoints (issue 12): a job resumed from a checkpoint gives the result of an uninterrupted run, bit for bit
// (wall time aside), for DDPG and NFAC with DL and EWC, resumed early, around the transfer and late; checkpointing
// changes nothing; a bad or foreign checkpoint is rejected naming the file.
#include <unistd.h>

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <set>

#include "../agents/job_fixture.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/runner/runner.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"
#include "../temp_dir.hpp"

namespace fs = std::filesystem;
using namespace sprout;
using sprout::testing::hide_dims_23;
using sprout::testing::point_mass_job;

namespace {
using Dir = sprout::testing::TempDir;

// The result JSON without its wall time and resumes: what must be identical.
std::string result_text(protocol::JobResult r) {
  r.wall_time_s = 0.0;
  r.resumed_from.clear();
  return protocol::to_json(r).dump();
}

// Runs `spec` with a checkpoint after every learning episode, kept as DIR/after-N.state (N episodes done).
protocol::JobResult run_keeping_checkpoints(const protocol::JobSpec& spec, const Dir& dir) {
  runner::RunOptions options;
  options.checkpoint_dir = dir.path().string();
  options.checkpoint_every = 1;
  options.on_progress = [&](const runner::Progress& p) {
    if (!p.checkpoint.empty()) fs::copy_file(p.checkpoint, dir.file("after-" + std::to_string(p.episode) + ".state"));
  };
  return runner::run_job(spec, options);
}

protocol::JobResult resume(const protocol::JobSpec& spec, const std::string& checkpoint) {
  runner::RunOptions options;
  options.resume_from = checkpoint;
  return runner::run_job(spec, options);
}

// Every DL and EWC path: BN restarted and Adam reset at the transfer, DDPG's replay wrapping around.
nlohmann::json with_transfer_resets(nlohmann::json patch) {
  patch["transfer"]["reset_batch_norm"] = true;
  patch["transfer"]["reset_adam"] = true;
  return patch;
}

void check_resumes_identically(const protocol::JobSpec& spec) {
  const protocol::JobResult uninterrupted = runner::run_job(spec);
  REQUIRE(uninterrupted.status == protocol::JobStatus::completed);
  REQUIRE(uninterrupted.transfers.size() == 1);
  const int transfer = uninterrupted.transfers[0].episode;  // the first learning episode with the new stage
  Dir dir;
  const protocol::JobResult checkpointed = run_keeping_checkpoints(spec, dir);
  CHECK(result_text(checkpointed) == result_text(uninterrupted));
  // Resumed before the first update, just before the transfer (it happens in the first resumed episode), just after
  // it, and late.
  const int budget = spec.budget.learning_episodes;
  for (int done : std::set<int>{2, transfer - 1, transfer, transfer + 1, budget - 1}) {
    INFO("resumed after " << done << " episodes (transfer at episode " << transfer << ")");
    const protocol::JobResult resumed = resume(spec, dir.file("after-" + std::to_string(done) + ".state"));
    CHECK(result_text(resumed) == result_text(uninterrupted));
    CHECK(resumed.resumed_from == std::vector<int>{done});
    CHECK(resumed == [&] {
      auto r = uninterrupted;
      r.wall_time_s = resumed.wall_time_s;
      r.resumed_from = {done};
      return r;
    }());
  }
}
}  // namespace

TEST_CASE("a DDPG job with DL and EWC resumed from a checkpoint gives the uninterrupted result bit for bit", "[runner]") {
  nlohmann::json patch = with_transfer_resets(hide_dims_23("ewc", 8));
  patch["algorithm"]["params"] = {{"replay_capacity", 400}, {"warmup", 100}, {"noise", "ou"}};
  patch["budget"] = {{"learning_episodes", 14}};
  check_resumes_identically(point_mass_job("ddpg", patch));
}

TEST_CASE("an NFAC job with DL and EWC resumed from a checkpoint gives the uninterrupted result bit for bit", "[runner]") {
  // The intrinsic-motivation trigger: its scores are part of the state.
  nlohmann::json patch = with_transfer_resets(hide_dims_23("ewc", 0));
  patch["development"]["trigger"] = {{"kind", "intrinsic_motivation"}, {"sm", 2}, {"wi", 3}};
  patch["budget"] = {{"learning_episodes", 20}};
  check_resumes_identically(point_mass_job("nfac", patch));
}

// The ODE env: nothing of its physics may outlive an episode.
TEST_CASE("a Half-Cheetah DDPG job with DL and EWC resumed from a checkpoint gives the uninterrupted result", "[runner]") {
  const auto spec = protocol::parse_job_spec(
      {{"env", {{"name", "half_cheetah"}, {"params", {{"max_steps", 40}}}}},
       {"algorithm", {{"name", "ddpg"}, {"params", {{"warmup", 64}, {"replay_capacity", 100}}}}},
       {"development", {{"plan", {{"thighs"}, {"knees"}}}, {"trigger", {{"kind", "fixed_episodes"}, {"episodes", {3}}}}}},
       {"transfer", {{"method", "ewc"}, {"reset_batch_norm", true}}},
       {"budget", {{"learning_episodes", 6}, {"test_episodes", 1}}}},
      "half_cheetah job");
  check_resumes_identically(spec);
}

TEST_CASE("a job checkpoints at its every K-th episode or after T seconds, and resumes from the last checkpoint", "[runner]") {
  const auto spec = point_mass_job("nfac", {{"budget", {{"learning_episodes", 7}}}});
  Dir dir;
  runner::RunOptions options;
  options.checkpoint_dir = dir.path().string();
  options.checkpoint_every = 3;
  std::vector<int> at;
  options.on_progress = [&](const runner::Progress& p) {
    if (!p.checkpoint.empty()) at.push_back(p.episode);
  };
  const auto full = runner::run_job(spec, options);
  CHECK(at == std::vector<int>{3, 6});
  const std::string path = runner::checkpoint_path(dir.path().string(), full.job_id);
  CHECK(path == dir.file(full.job_id + ".state"));
  CHECK(result_text(resume(spec, path)) == result_text(full));
  // A time interval that every episode outlasts: a checkpoint after each but the last.
  options.checkpoint_every = 0;
  options.checkpoint_every_s = 1e-9;
  at.clear();
  runner::run_job(spec, options);
  CHECK(at == std::vector<int>{1, 2, 3, 4, 5, 6});
}

TEST_CASE("a truncated, corrupt or foreign checkpoint is rejected naming the file", "[runner]") {
  const auto spec = point_mass_job("ddpg", {{"budget", {{"learning_episodes", 3}}}});
  Dir dir;
  run_keeping_checkpoints(spec, dir);
  const std::string good = dir.file("after-1.state"), bad = dir.file("bad.state");
  const std::string bytes = util::read_text_file(good, "the checkpoint");
  const auto write = [&](const std::string& text) { std::ofstream(bad, std::ios::binary) << text; };
  write(bytes.substr(0, bytes.size() - 100));
  CHECK_THROWS_AS(resume(spec, bad), util::InputError);
  CHECK_THROWS_WITH(resume(spec, bad), Catch::Contains(bad) && Catch::Contains("truncated"));
  std::string flipped = bytes;
  flipped[bytes.size() / 2] = static_cast<char>(flipped[bytes.size() / 2] ^ 0x10);
  write(flipped);
  CHECK_THROWS_WITH(resume(spec, bad), Catch::Contains(bad) && Catch::Contains("corrupt"));
  auto other = spec;
  other.seed = 1;
  CHECK_THROWS_WITH(resume(other, good), Catch::Contains(good) && Catch::Contains("another job"));
  CHECK_THROWS_WITH(resume(spec, dir.file("missing.state")), Catch::Contains("missing.state"));
}

TEST_CASE("a job offered checkpoints skips missing, damaged and foreign ones and continues from the first that loads",
          "[runner]") {
  const auto spec = point_mass_job("ddpg", {{"budget", {{"learning_episodes", 6}}}});
  const protocol::JobResult uninterrupted = runner::run_job(spec);
  Dir dir;
  run_keeping_checkpoints(spec, dir);
  const std::string damaged = dir.file("damaged.state");
  std::ofstream(damaged, std::ios::binary) << "not a checkpoint";
  auto other = spec;
  other.seed = 7;
  Dir other_dir;
  run_keeping_checkpoints(other, other_dir);
  std::vector<std::string> skipped;
  runner::RunOptions options;
  options.on_resume_skipped = [&](const std::string& path, const std::string&) { skipped.push_back(path); };
  options.resume_candidates = {dir.file("missing.state"), damaged, other_dir.file("after-4.state"),
                               dir.file("after-3.state"), dir.file("after-5.state")};
  const protocol::JobResult resumed = runner::run_job(spec, options);
  CHECK(skipped == std::vector<std::string>{damaged, other_dir.file("after-4.state")});  // a missing file is no news
  CHECK(resumed.resumed_from == std::vector<int>{3});
  CHECK(result_text(resumed) == result_text(uninterrupted));

  SECTION("none loads: the job starts from episode 0") {
    options.resume_candidates = {damaged, dir.file("missing.state")};
    const protocol::JobResult fresh = runner::run_job(spec, options);
    CHECK(fresh.resumed_from.empty());
    CHECK(result_text(fresh) == result_text(uninterrupted));
  }
}

TEST_CASE("a run resumed twice records both episodes it continued from", "[runner]") {
  const auto spec = point_mass_job("nfac", {{"budget", {{"learning_episodes", 6}}}});
  Dir first, second;
  run_keeping_checkpoints(spec, first);
  runner::RunOptions options;
  options.resume_from = first.file("after-2.state");
  options.checkpoint_dir = second.path().string();
  options.checkpoint_every = 2;
  options.on_progress = [&](const runner::Progress& p) {
    if (p.episode == 4) fs::copy_file(p.checkpoint, second.file("kept.state"));
  };
  (void)runner::run_job(spec, options);
  const protocol::JobResult twice = resume(spec, second.file("kept.state"));
  CHECK(twice.resumed_from == std::vector<int>{2, 4});
  CHECK(result_text(twice) == result_text(runner::run_job(spec)));
}

TEST_CASE("a run continued to a larger budget from the shorter job's last checkpoint equals the longer job's run",
          "[runner]") {
  // DDPG with DL and EWC, the transfer (episode 4) within the shorter budget.
  nlohmann::json patch = with_transfer_resets(hide_dims_23("ewc", 4));
  patch["algorithm"]["params"] = {{"replay_capacity", 400}, {"warmup", 100}, {"noise", "ou"}};
  patch["budget"] = {{"learning_episodes", 6}};
  const auto shorter = point_mass_job("ddpg", patch);
  patch["budget"] = {{"learning_episodes", 14}};
  const auto longer = point_mass_job("ddpg", patch);
  REQUIRE(protocol::job_id(shorter) != protocol::job_id(longer));
  REQUIRE(protocol::run_id(shorter) == protocol::run_id(longer));

  Dir dir;
  runner::RunOptions at_end;
  at_end.checkpoint_dir = dir.path().string();
  at_end.checkpoint_at_end = true;
  const protocol::JobResult first = runner::run_job(shorter, at_end);
  const std::string checkpoint = runner::checkpoint_path(dir.path().string(), protocol::job_id(shorter));
  REQUIRE(fs::exists(checkpoint));
  const protocol::JobResult continued = resume(longer, checkpoint);
  const protocol::JobResult from_start = runner::run_job(longer);
  CHECK(continued.job_id == protocol::job_id(longer));
  CHECK(continued.resumed_from == std::vector<int>{6});
  CHECK(result_text(continued) == result_text(from_start));
  CHECK(continued.transfers.size() == 1);
  // The shorter job's result is the longer one's first 6 episodes.
  REQUIRE(first.learning.size() == 6);
  CHECK(std::equal(first.learning.begin(), first.learning.end(), from_start.learning.begin()));

  // A checkpoint beyond the budget, or of another run, does not continue it.
  CHECK_THROWS_WITH(resume(point_mass_job("ddpg", {{"budget", {{"learning_episodes", 4}}}}), checkpoint),
                    Catch::Contains("another job"));
  nlohmann::json cut = patch;
  cut["budget"] = {{"learning_episodes", 5}};
  CHECK_THROWS_WITH(resume(point_mass_job("ddpg", cut), checkpoint), Catch::Contains("outside the budget"));
}

TEST_CASE("a dummy job with a quality curve resumed from a checkpoint gives the uninterrupted result bit for bit",
          "[runner]") {
  const auto spec = protocol::parse_job_spec(
      {{"env", {{"name", "dummy"}, {"params", {{"action_dim", 2}}}}},
       {"algorithm", {{"name", "dummy"}, {"params", {{"quality", 60}, {"tau", 5}, {"seed_sd", 20}, {"episode_sd", 10}}}}},
       {"seed", 3},
       {"budget", {{"learning_episodes", 12}, {"test_episodes", 2}}}},
      "dummy quality job");
  const protocol::JobResult uninterrupted = runner::run_job(spec);
  Dir dir;
  CHECK(result_text(run_keeping_checkpoints(spec, dir)) == result_text(uninterrupted));
  for (int done : {1, 6, 11}) {
    INFO("resumed after " << done << " episodes");
    CHECK(result_text(resume(spec, dir.file("after-" + std::to_string(done) + ".state"))) == result_text(uninterrupted));
  }
}
