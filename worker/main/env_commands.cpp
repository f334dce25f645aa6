// `sprout-worker env list | info | rollout` (render: render_command.cpp).
#include <cstdio>
#include <iostream>
#include <memory>

#include "cli_support.hpp"
#include "commands.hpp"
#include "rollout.hpp"
#include "sprout/envs/env.hpp"

namespace sprout::worker {
namespace {

struct InfoOptions {
  std::string env;                  // the env name
  std::vector<std::string> params;  // KEY=VALUE items
  bool json = false;                // one JSON object instead of text
};

struct RolloutOptions {
  std::string env;
  std::vector<std::string> params;
  std::optional<int> steps;         // at most this many steps (default: until the episode ends / the file's lines)
  std::string actions;              // zero | const:V | random:SEED | FILE
  std::uint64_t seed = 0;           // env reset seed
  double gamma = 0.99;              // discount of the summary's discounted return
};

const char* kind_name(envs::ParamSpec::Kind k) {
  switch (k) {
    case envs::ParamSpec::Kind::real: return "real";
    case envs::ParamSpec::Kind::integer: return "integer";
    case envs::ParamSpec::Kind::boolean: return "boolean";
  }
  return "real";
}

// A parameter value as JSON of its kind: an integer, a boolean or a real.
ojson param_value(const envs::ParamSpec& s, double v) {
  switch (s.kind) {
    case envs::ParamSpec::Kind::integer: return static_cast<long long>(v);
    case envs::ParamSpec::Kind::boolean: return v != 0.0;
    case envs::ParamSpec::Kind::real: break;
  }
  return json_real(v);
}

std::string param_text(const envs::ParamSpec& s, double v) {
  if (s.kind == envs::ParamSpec::Kind::boolean) return v != 0.0 ? "true" : "false";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string index_list(const std::vector<int>& xs) {
  std::string out = "[";
  for (std::size_t i = 0; i < xs.size(); ++i) out += (i ? ", " : "") + std::to_string(xs[i]);
  return out + "]";
}

ojson info_json(const envs::EnvInfo& info, const envs::EnvParams& resolved) {
  ojson groups = ojson::array();
  for (const auto& g : info.limb_groups) groups.push_back({{"name", g.name}, {"state", g.state}, {"action", g.action}});
  ojson params = ojson::object();
  for (const auto& s : envs::env_param_specs(info.name))
    params[s.name] = {{"kind", kind_name(s.kind)},   {"default", param_value(s, s.default_value)},
                      {"min", param_value(s, s.min)}, {"max", param_value(s, s.max)},
                      {"value", param_value(s, resolved.at(s.name))}, {"doc", s.doc}};
  return {{"name", info.name},
          {"obs_dim", info.obs_dim},
          {"action_dim", info.action_dim},
          {"observation_names", info.observation_names},
          {"action_names", info.action_names},
          {"reward_terms", info.reward_term_names},
          {"limb_groups", groups},
          {"total_mass", json_real(info.total_mass)},
          {"params", params}};
}

void print_info_text(const envs::EnvInfo& info, const envs::EnvParams& resolved) {
  std::printf("%s: obs_dim %d, action_dim %d, total mass %.6g kg\n", info.name.c_str(), info.obs_dim,
              info.action_dim, info.total_mass);
  std::printf("observations:\n");
  for (int i = 0; i < info.obs_dim; ++i) std::printf("  %3d  %s\n", i, info.observation_names[i].c_str());
  std::printf("actions:\n");
  for (int i = 0; i < info.action_dim; ++i) std::printf("  %3d  %s\n", i, info.action_names[i].c_str());
  std::printf("reward terms:");
  for (const auto& t : info.reward_term_names) std::printf(" %s", t.c_str());
  std::printf("\nlimb groups (name, state indices, action indices):\n");
  for (const auto& g : info.limb_groups)
    std::printf("  %-14s state %-22s action %s\n", g.name.c_str(), index_list(g.state).c_str(),
                index_list(g.action).c_str());
  std::printf("parameters (name, kind, value, default, [min, max], doc):\n");
  for (const auto& s : envs::env_param_specs(info.name))
    std::printf("  %-28s %-8s %-10s default %-8s [%s, %s]  %s\n", s.name.c_str(), kind_name(s.kind),
                param_text(s, resolved.at(s.name)).c_str(), param_text(s, s.default_value).c_str(),
                param_text(s, s.min).c_str(), param_text(s, s.max).c_str(), s.doc.c_str());
}

int info_command(const InfoOptions& o) {
  const envs::EnvParams params = parse_env_params(o.env, o.params);
  const auto env = envs::make_env(o.env, params);
  const envs::EnvParams resolved = envs::resolve_env_params(o.env, params);
  if (o.json)
    std::cout << info_json(env->info(), resolved).dump() << "\n";
  else
    print_info_text(env->info(), resolved);
  return 0;
}

int rollout_command(const RolloutOptions& o) {
  const auto env = envs::make_env(o.env, parse_env_params(o.env, o.params));
  const envs::EnvInfo& info = env->info();
  const auto source = parse_action_source(o.actions, info.action_dim);
  const auto print_step = [&](int step, std::span<const double> action, const envs::StepResult* r) {
    if (r == nullptr) return;
    ojson terms = ojson::object();
    for (std::size_t i = 0; i < info.reward_term_names.size() && i < r->reward_terms.size(); ++i)
      terms[info.reward_term_names[i]] = json_real(r->reward_terms[i]);
    ojson line = {{"step", step},          {"obs", json_reals(r->observation)}, {"action", json_reals(action)},
                  {"reward", json_real(r->reward)}, {"terms", terms},       {"terminated", r->terminated},
                  {"truncated", r->truncated}};
    if (r->diverged) line["diverged"] = *r->diverged;
    std::cout << line.dump() << "\n";
  };
  const RolloutSummary s = roll_out(*env, *source, o.seed, o.steps, o.gamma, print_step);
  ojson summary = {{"steps", s.steps},
                   {"return", json_real(s.return_)},
                   {"discounted_return", json_real(s.discounted_return)},
                   {"terminated", s.terminated},
                   {"truncated", s.truncated},
                   {"reset_reward", json_real(s.reset_reward)},
                   {"gamma", o.gamma},
                   {"env", info.name},
                   {"env_seed", o.seed},
                   {"actions", source->describe()}};
  if (s.diverged) summary["diverged"] = *s.diverged;
  std::cout << ojson{{"summary", summary}}.dump() << std::endl;
  return 0;
}

}  // namespace

void add_env_commands(CLI::App& app, Action& action) {
  auto* env = app.add_subcommand("env", "list, describe, play and draw envs");
  env->require_subcommand(1);

  auto* list = env->add_subcommand("list", "print the name of every env, one a line");
  list->callback([&action] {
    action = [] {
      for (const auto& name : envs::env_names()) std::printf("%s\n", name.c_str());
      return 0;
    };
  });

  auto info = std::make_shared<InfoOptions>();
  auto* info_cmd = env->add_subcommand("info", "dims, names, reward terms, limb groups, parameters and mass of an env");
  info_cmd->add_option("ENV", info->env, "the env name (see env list)")->required();
  info_cmd->add_option("--param,-p", info->params, "an env parameter KEY=VALUE (repeatable)");
  info_cmd->add_flag("--json", info->json, "one JSON object instead of text");
  info_cmd->callback([info, &action] { action = [info] { return info_command(*info); }; });

  auto roll = std::make_shared<RolloutOptions>();
  auto* roll_cmd = env->add_subcommand(
      "rollout", "play one episode with given actions; one JSON line per step, then a summary line");
  roll_cmd->add_option("--env", roll->env, "the env name")->required();
  roll_cmd->add_option("--param,-p", roll->params, "an env parameter KEY=VALUE (repeatable)");
  roll_cmd->add_option("--steps", roll->steps, "at most N steps (default: until the episode ends, or the file's lines)")
      ->check(CLI::Range(1, 100000000));
  roll_cmd->add_option("--actions", roll->actions, "zero | const:V | const:V1,...,Vn | random:SEED | FILE")->required();
  roll_cmd->add_option("--seed", roll->seed, "the env reset seed (the current envs reset deterministically)");
  roll_cmd->add_option("--gamma", roll->gamma, "discount of the summary's discounted_return")->check(CLI::Range(0.0, 1.0));
  roll_cmd->callback([roll, &action] { action = [roll] { return rollout_command(*roll); }; });

  add_render_command(*env, action);
}

}  // namespace sprout::worker
