// `sprout-worker env render`: a picture of one rollout (given actions, or a saved actor) as SVG, and as PNG when
// rsvg-convert or ImageMagick's convert is on PATH.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "rollout.hpp"
#include "svg_render.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/runner/replay.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

namespace sprout::worker {
namespace {

struct RenderOptions {
  std::string env;                     // with --actions: the env name
  std::vector<std::string> params;     // with --actions: KEY=VALUE items
  std::string actions;                 // zero | const:V | random:SEED | FILE
  std::optional<std::string> result;   // or: a result whose actor plays
  std::string policy = "best";         // with --result: best | final
  std::optional<std::string> job;      // with --result: the job spec, for results that carry none
  std::optional<int> steps;            // at most N steps
  std::optional<int> every;            // a frame every K steps (default: about 10 frames)
  std::optional<std::uint64_t> seed;   // env reset seed (default: 0; with --result, the recorded test's)
  std::string out;                     // the SVG path
};

// Writes the PNG beside the SVG with the first converter found; returns the line to print.
std::string convert_to_png(const std::string& svg_path) {
  const std::string png = std::filesystem::path(svg_path).replace_extension(".png").string();
  if (const std::string rsvg = util::find_program("rsvg-convert"); !rsvg.empty()) {
    if (util::run_program(rsvg, {"rsvg-convert", "--background-color=white", "-o", png, svg_path})) return "wrote " + png;
    return "rsvg-convert failed: no PNG written";
  }
  if (const std::string convert = util::find_program("convert"); !convert.empty()) {
    if (util::run_program(convert, {"convert", svg_path, png})) return "wrote " + png;
    return "ImageMagick convert failed: no PNG written";
  }
  return "no PNG: neither rsvg-convert (librsvg2-bin) nor ImageMagick convert is on PATH";
}

std::string short_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  return buf;
}

int render_command(const RenderOptions& o) {
  if (o.result.has_value() == !o.actions.empty())
    throw util::InputError("render needs one source of actions", {"", "--actions / --result",
                                                                  o.result ? "both" : "neither",
                                                                  "either --env ENV --actions ... or --result RESULT"});
  std::unique_ptr<envs::Env> env;
  std::optional<runner::Replay> replay;
  std::unique_ptr<ActionSource> source;
  std::string what;
  double gamma = 0.99;
  std::uint64_t env_seed = o.seed.value_or(0);
  if (o.result && (!o.env.empty() || !o.params.empty()))
    throw util::InputError("render --result takes its env from the result's job", {"", "--env / --param",
                                                                                 o.env.empty() ? "--param" : o.env,
                                                                                 "no --env or --param with --result"});
  if (o.result) {
    const LoadedResult loaded = load_result(*o.result, o.job);
    const runner::Policy policy = parse_policy(o.policy);
    const protocol::ActorSnapshot& actor = policy_actor(loaded.result, policy);
    replay = runner::make_replay(loaded.spec, actor, *o.result + " /" + o.policy + "_actor");
    gamma = replay->gamma;
    what = std::string(protocol::algorithm_name(loaded.spec.algorithm.name)) + " " + o.policy +
           " actor (after learning episode " + std::to_string(actor.episode) + ")";
    source = agent_source(*replay->agent, what);
    if (!o.seed)
      if (auto test = runner::recorded_test(loaded.result, policy))
        env_seed = runner::test_env_seed(loaded.spec, test->episode, test->index);
  } else {
    if (o.env.empty()) throw util::InputError("render --actions needs --env", {"", "--env", "", "an env name"});
    env = envs::make_env(o.env, parse_env_params(o.env, o.params));
    source = parse_action_source(o.actions, env->info().action_dim);
    what = "actions " + source->describe();
  }
  envs::Env& e = replay ? *replay->env : *env;

  std::vector<Frame> all;  // every state; the drawn ones are picked afterwards
  const RolloutSummary s = roll_out(e, *source, env_seed, o.steps, gamma,
                                    [&](int step, std::span<const double>, const envs::StepResult*) {
                                      all.push_back({step, e.shapes()});
                                    });
  const int every = o.every.value_or(std::max(1, (s.steps + 9) / 10));
  Picture picture;
  for (const Frame& f : all)
    if (f.step % every == 0 || f.step == s.steps) picture.frames.push_back(f);
  picture.title = e.info().name + ": " + std::to_string(s.steps) + " steps, return " + short_number(s.return_) +
                  ", discounted " + short_number(s.discounted_return) +
                  (s.terminated ? " (terminated)" : s.truncated ? " (time limit)" : "") +
                  (s.diverged ? " (diverged)" : "");
  picture.subtitle = what + "; side view (x-z), a frame every " + std::to_string(every) + " steps";
  if (picture.frames.front().shapes.empty()) picture.subtitle += "; this env has no bodies to draw";
  util::write_file_atomically(o.out, render_svg(picture));
  std::printf("wrote %s (%zu frames, %d steps, return %.6g)\n", o.out.c_str(), picture.frames.size(), s.steps,
              s.return_);
  std::printf("%s\n", convert_to_png(o.out).c_str());
  return 0;
}

}  // namespace

void add_render_command(CLI::App& env_app, Action& action) {
  auto o = std::make_shared<RenderOptions>();
  auto* r = env_app.add_subcommand("render", "draw a rollout as a side-view SVG strip (and a PNG beside it); "
                                             "`sprout env render --db DB --job ID` draws a stored job's actor");
  r->add_option("--env", o->env, "the env name (with --actions)");
  r->add_option("--param,-p", o->params, "an env parameter KEY=VALUE (with --actions; repeatable)");
  r->add_option("--actions", o->actions, "zero | const:V | const:V1,...,Vn | random:SEED | FILE");
  r->add_option("--result", o->result, "a result (JSON) whose saved actor plays instead");
  r->add_option("--policy", o->policy, "with --result: best or final (also called last)")->transform(policy_names());
  r->add_option("--job", o->job, "with --result: the job spec, for results that carry none");
  r->add_option("--steps", o->steps, "at most N steps")->check(CLI::Range(1, 100000000));
  r->add_option("--every", o->every, "a frame every K steps (default: about 10 frames)")->check(CLI::Range(1, 100000000));
  r->add_option("--seed", o->seed, "the env reset seed (default 0; with --result, the recorded test episode's)");
  r->add_option("--out,-o", o->out, "the SVG to write (a .png is written beside it)")->required();
  r->callback([o, &action] { action = [o] { return render_command(*o); }; });
}

}  // namespace sprout::worker
