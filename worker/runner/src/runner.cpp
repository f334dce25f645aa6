#include "sprout/runner/runner.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>

#include "sprout/agents/factory.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/json_text.hpp"
#include "sprout/protocol/plan.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/util/build_info.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"
#include "sprout/util/seed.hpp"
#include "sprout/util/state_archive.hpp"

namespace sprout::runner {

double job_gamma(const protocol::JobSpec& spec) {
  switch (spec.algorithm.name) {
    case protocol::Algorithm::ddpg: return spec.algorithm.ddpg.gamma;
    case protocol::Algorithm::nfac: return spec.algorithm.nfac.gamma;
    case protocol::Algorithm::dummy: return 0.99;
  }
  return 0.99;
}

EpisodeOutcome play_episode(envs::Env& env, agents::Agent& agent, std::uint64_t env_seed, bool learning, double gamma) {
  EpisodeOutcome out;
  const auto obs = env.reset(env_seed);
  const double start_x = env.forward_position();
  const double reset_reward = env.reset_reward();
  agent.begin_episode(obs, reset_reward, learning);
  out.discounted_return = reset_reward;
  double discount = 1.0;
  for (;;) {
    const envs::StepResult& r = env.step(agent.act());
    ++out.steps;
    out.distance = env.forward_position() - start_x;
    if (r.diverged) {
      out.diverged = *r.diverged;
      return out;
    }
    for (double v : r.observation)
      if (!std::isfinite(v)) {
        out.diverged = "non-finite observation at step " + std::to_string(out.steps);
        return out;
      }
    out.return_ += r.reward;
    discount *= gamma;
    out.discounted_return += discount * r.reward;
    agent.observe(r.reward, r.observation, r.terminated);
    if (r.terminated || r.truncated) {
      out.terminated = r.terminated;
      break;
    }
  }
  agent.end_episode();
  if (!out.diverged && agent.diverged()) out.diverged = agent.diverged();
  return out;
}

protocol::ActorSnapshot to_snapshot(const nn::MlpState& s, int episode) {
  protocol::ActorSnapshot snap;
  snap.parameters.assign(s.params.data(), s.params.data() + s.params.size());
  if (s.bn_mean_sum.size() > 0) {
    snap.bn_running.push_back(static_cast<double>(s.bn_count));
    snap.bn_running.insert(snap.bn_running.end(), s.bn_mean_sum.data(), s.bn_mean_sum.data() + s.bn_mean_sum.size());
    snap.bn_running.insert(snap.bn_running.end(), s.bn_var_sum.data(), s.bn_var_sum.data() + s.bn_var_sum.size());
  }
  snap.state_mask.assign(s.input_theta.data(), s.input_theta.data() + s.input_theta.size());
  snap.action_mask.assign(s.output_theta.data(), s.output_theta.data() + s.output_theta.size());
  snap.episode = episode;
  return snap;
}

namespace {
nn::Vector to_vector(const std::vector<double>& v, std::size_t from, std::size_t count) {
  nn::Vector out(static_cast<Eigen::Index>(count));
  for (std::size_t i = 0; i < count; ++i) out[static_cast<Eigen::Index>(i)] = static_cast<nn::Scalar>(v[from + i]);
  return out;
}
}  // namespace

nn::MlpState from_snapshot(const protocol::ActorSnapshot& snap) {
  nn::MlpState s;
  s.params = to_vector(snap.parameters, 0, snap.parameters.size());
  if (!snap.bn_running.empty()) {
    const std::size_t dim = (snap.bn_running.size() - 1) / 2;
    s.bn_count = static_cast<nn::Scalar>(snap.bn_running[0]);
    s.bn_mean_sum = to_vector(snap.bn_running, 1, dim);
    s.bn_var_sum = to_vector(snap.bn_running, 1 + dim, dim);
  }
  s.input_theta = to_vector(snap.state_mask, 0, snap.state_mask.size());
  s.output_theta = to_vector(snap.action_mask, 0, snap.action_mask.size());
  return s;
}

namespace {

// A job between learning episodes: all that a checkpoint holds. The env holds nothing: it is rebuilt from the job
// at every reset, and its per-episode seeds come from env_rng.
struct JobState {
  explicit JobState(const protocol::JobSpec& spec)
      : env(envs::make_env(spec.env.name, spec.env.params)),
        env_rng(util::stream_rng(spec.seed, util::stream::kEnv)),
        budget(spec.budget.learning_episodes) {
    const auto& info = env->info();
    const protocol::ResolvedPlan plan = protocol::resolve_plan(spec);
    agent = agents::make_agent(spec, info.obs_dim, info.action_dim, {plan.state_stage, plan.action_stage});
    result.job_id = protocol::job_id(spec);
    run_id = protocol::run_id(spec);
    result.build_id = util::build_id();
    result.spec = protocol::canonicalize(spec);
  }

  std::unique_ptr<envs::Env> env;
  std::unique_ptr<agents::Agent> agent;
  util::Rng env_rng;
  int budget;                  // learning episodes
  std::string run_id;          // protocol::run_id
  protocol::JobResult result;  // the curves so far
  double best_test = -std::numeric_limits<double>::infinity();
  int next_episode = 0;
  double elapsed_before = 0.0;  // wall time of the runs before a resume
};

// The curves so far as the result's JSON (protocol::to_json, whose reals read back bit for bit): the one encoder of
// a result. A load takes the curves and resumed_from from the file and keeps this job's identity (a continuation
// has another id and spec).
template <class Archive, class Result>
void curves_field(Archive& a, Result& result) {
  std::string json;
  if constexpr (!Archive::loading) json = protocol::to_json(result).dump();
  a.field("result", json);
  if constexpr (Archive::loading) {
    protocol::JobResult saved =
        protocol::parse_job_result(protocol::parse_json(json, {a.source(), "a job result"}), a.source());
    result.learning = std::move(saved.learning);
    result.tests = std::move(saved.tests);
    result.transfers = std::move(saved.transfers);
    result.best_actor = std::move(saved.best_actor);
    result.resumed_from = std::move(saved.resumed_from);
  }
}

// Another build may compute other numbers, so only this build's checkpoints of this job are resumed, or of a job of
// the same run with another budget (a continuation: its curves are a prefix of this job's).
template <class Archive, class Job>
void identity_fields(Archive& a, Job& job) {
  std::string job_id = job.result.job_id, run_id = job.run_id, build_id = job.result.build_id;
  a.field("job_id", job_id);
  a.field("run_id", run_id);
  if constexpr (Archive::loading)
    if (job_id != job.result.job_id && run_id != job.run_id)
      a.fail("the checkpoint is of another job", job_id, job.result.job_id + " or a job of its run " + job.run_id);
  a.field("build_id", build_id);
  if constexpr (Archive::loading)
    if (build_id != job.result.build_id) a.fail("the checkpoint was written by another build", build_id, job.result.build_id);
}

// A checkpoint's fields; `elapsed_s` is the job's wall time so far. A load checks the job's identity first.
template <class Archive, class Job>
void checkpoint_fields(Archive& a, Job& job, double& elapsed_s) {
  a.section("job", [&] {
    identity_fields(a, job);
    a.field("next_episode", job.next_episode);
    if constexpr (Archive::loading)
      if (job.next_episode < 0 || job.next_episode > job.budget)
        a.fail("the checkpoint's episode is outside the budget", std::to_string(job.next_episode),
               "at most " + std::to_string(job.budget));
    a.field("elapsed_s", elapsed_s);
    a.field("best_test", job.best_test);
  });
  a.section("env_rng", job.env_rng);
  a.section("curves", [&] { curves_field(a, job.result); });
  if constexpr (Archive::loading) job.result.resumed_from.push_back(job.next_episode);
  a.section("agent", *job.agent);
}

void save_checkpoint(const std::string& path, const JobState& job, double elapsed_s) {
  util::StateWriter out;
  checkpoint_fields(out, job, elapsed_s);
  util::write_state_file(path, std::move(out));
}

void load_checkpoint(const std::string& path, JobState& job) {
  util::StateReader in = util::read_state_file(path);
  checkpoint_fields(in, job, job.elapsed_before);
  in.finish();
}

}  // namespace

std::string checkpoint_path(const std::string& dir, const std::string& job_id) {
  return (std::filesystem::path(dir) / (job_id + ".state")).string();
}

namespace {

// The job's state at its start, or continued from options.resume_from (which must load) or else from the first of
// options.resume_candidates that loads.
std::unique_ptr<JobState> starting_state(const protocol::JobSpec& spec, const RunOptions& options) {
  auto job = std::make_unique<JobState>(spec);
  if (!options.resume_from.empty()) {
    load_checkpoint(options.resume_from, *job);
    return job;
  }
  for (const std::string& path : options.resume_candidates) {
    if (!std::filesystem::is_regular_file(path)) continue;
    auto resumed = std::make_unique<JobState>(spec);  // a failed load leaves its state half-read
    try {
      load_checkpoint(path, *resumed);
      return resumed;
    } catch (const util::InputError& e) {
      if (options.on_resume_skipped) options.on_resume_skipped(path, e.what());
    }
  }
  return job;
}

}  // namespace

protocol::JobResult run_job(const protocol::JobSpec& spec, const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::unique_ptr<JobState> state = starting_state(spec, options);
  JobState& job = *state;
  const auto elapsed = [&] {
    return job.elapsed_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const bool checkpointing = !options.checkpoint_dir.empty() && (options.checkpoint_every > 0 ||
                                                                 options.checkpoint_every_s > 0.0 || options.checkpoint_at_end);
  double last_checkpoint_s = elapsed();
  const auto checkpoint_due = [&](int episodes_done) {
    if (!checkpointing) return false;
    if (episodes_done >= spec.budget.learning_episodes) return options.checkpoint_at_end;
    if (options.checkpoint_every > 0 && episodes_done % options.checkpoint_every == 0) return true;
    return options.checkpoint_every_s > 0.0 && elapsed() - last_checkpoint_s >= options.checkpoint_every_s;
  };
  const std::string checkpoint = checkpointing ? checkpoint_path(options.checkpoint_dir, job.result.job_id) : "";
  if (checkpointing) util::check_output_file(checkpoint);  // before the job, not after its first K episodes
  envs::Env& env = *job.env;
  agents::Agent& agent = *job.agent;
  protocol::JobResult& result = job.result;
  const double gamma = job_gamma(spec);
  Progress progress;
  progress.total = spec.budget.learning_episodes;
  for (int episode = job.next_episode; episode < spec.budget.learning_episodes; ++episode) {
    const int stage_before = agent.stage();
    const EpisodeOutcome learned = play_episode(env, agent, job.env_rng.next_u64(), true, gamma);
    if (agent.stage() != stage_before) result.transfers.push_back({episode, agent.stage()});
    result.learning.push_back({episode, learned.steps, learned.return_, learned.discounted_return, agent.stage()});
    if (learned.diverged) {
      result.status = protocol::JobStatus::diverged;
      result.diverged_episode = episode;
      result.diverged_reason = *learned.diverged;
      break;
    }
    progress.test_return = std::numeric_limits<double>::quiet_NaN();
    for (int k = 0; k < spec.budget.test_episodes; ++k) {
      const EpisodeOutcome tested = play_episode(env, agent, job.env_rng.next_u64(), false, gamma);
      result.tests.push_back({episode, k, tested.steps, tested.return_, tested.discounted_return, tested.distance});
      progress.test_return = tested.return_;
      if (tested.diverged) {
        result.status = protocol::JobStatus::diverged;
        result.diverged_episode = episode;
        result.diverged_reason = *tested.diverged;
        break;
      }
      if (tested.discounted_return > job.best_test) {
        job.best_test = tested.discounted_return;
        result.best_actor = to_snapshot(agent.actor_state(), episode);
      }
    }
    if (result.status == protocol::JobStatus::diverged) break;
    job.next_episode = episode + 1;
    progress.checkpoint.clear();
    if (checkpoint_due(job.next_episode)) {
      last_checkpoint_s = elapsed();
      save_checkpoint(checkpoint, job, last_checkpoint_s);
      progress.checkpoint = checkpoint;
    }
    if (options.on_progress) {
      progress.episode = episode + 1;
      progress.stage = agent.stage();
      progress.train_return = learned.return_;
      progress.best_test_discounted = job.best_test;
      progress.elapsed_s = elapsed();
      options.on_progress(progress);
    }
  }
  result.final_actor = to_snapshot(agent.actor_state(), static_cast<int>(result.learning.size()) - 1);
  if (result.best_actor.parameters.empty()) result.best_actor = result.final_actor;
  result.wall_time_s = elapsed();
  return std::move(result);
}

}  // namespace sprout::runner
