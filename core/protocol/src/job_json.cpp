// Parsing and validation of job specs (the reading half of job_json.hpp; job_json_write.cpp writes).
#include "sprout/protocol/job_json.hpp"

#include <climits>
#include <cmath>
#include <map>

#include "job_fields.hpp"
#include "sprout/protocol/json_read.hpp"
#include "sprout/protocol/json_text.hpp"
#include "sprout/protocol/catalogue.hpp"
#include "sprout/protocol/plan.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

namespace sprout::protocol {
namespace {

using detail::json;
using detail::ObjectReader;
using detail::Where;

const json& or_null(const json* v) {
  static const json null_value;
  return v ? *v : null_value;
}

const CatalogueEntry& parse_env(const json& v, const Where& at, EnvSpec& out) {
  ObjectReader r(v, at);
  if (const json* name = r.find("name")) out.name = detail::read_string(*name, at / "name");
  const CatalogueEntry* entry = find_catalogue_entry(out.name);
  if (!entry) {
    std::string all;
    for (const auto& e : env_catalogue()) all += (all.empty() ? "" : ", ") + e.name;
    detail::fail(at / "name", json(out.name), "unknown env", "one of " + all);
  }
  ObjectReader p(or_null(r.find("params")), at / "params");
  out.params.clear();
  for (const auto& cp : entry->params) {
    double value = cp.default_value;
    if (const json* pv = p.find(cp.name)) {
      const Where pat = p.at(cp.name);
      switch (cp.kind) {
        case CatalogueParam::Kind::real: value = detail::read_real(*pv, pat, {cp.min, cp.max}); break;
        case CatalogueParam::Kind::integer:
          value = static_cast<double>(detail::read_integer(*pv, pat, static_cast<std::int64_t>(std::ceil(cp.min)),
                                                           static_cast<std::int64_t>(std::floor(cp.max))));
          break;
        case CatalogueParam::Kind::boolean: value = detail::read_bool(*pv, pat) ? 1.0 : 0.0; break;
      }
    }
    out.params[cp.name] = value;
  }
  p.finish(entry->name + " params");
  r.finish("env");
  return *entry;
}

// Canonical form: without a quality, the knobs of its curve cannot affect the run (PROTOCOL.md 1.3).
void drop_unused_quality_knobs(DummyAgentSpec& s) {
  if (s.quality) return;
  const DummyAgentSpec defaults;
  s.tau = defaults.tau;
  s.seed_sd = defaults.seed_sd;
  s.episode_sd = defaults.episode_sd;
}

void parse_algorithm(const json& v, const Where& at, AlgorithmSpec& out) {
  ObjectReader r(v, at);
  r.name("name", out.name, detail::algorithm_names());
  ObjectReader p(or_null(r.find("params")), at / "params");
  switch (out.name) {
    case Algorithm::ddpg:
      detail::read_fields(p, out.ddpg, detail::ddpg_fields());
      p.name("noise", out.ddpg.noise, detail::noise_names());
      if (out.ddpg.noise == DdpgNoise::truncated_gaussian && !(out.ddpg.noise_sigma > 0.0))
        detail::fail(p.at("noise_sigma"), json(out.ddpg.noise_sigma), "truncated_gaussian noise needs a positive std",
                     "a number in (0, 10]");
      break;
    case Algorithm::nfac: detail::read_fields(p, out.nfac, detail::nfac_fields()); break;
    case Algorithm::dummy:
      detail::read_fields(p, out.dummy, detail::dummy_fields());
      drop_unused_quality_knobs(out.dummy);
      break;
  }
  p.finish(std::string(algorithm_name(out.name)) + " params");
  r.finish("algorithm");
}

std::vector<int> parse_hidden(const json& v, const Where& at) {
  const json& a = detail::read_array(v, at);
  if (a.size() > static_cast<std::size_t>(detail::kMaxHiddenLayers))
    detail::fail(at, v, "too many hidden layers", "at most " + std::to_string(detail::kMaxHiddenLayers) + " layers");
  std::vector<int> out;
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(detail::read_int(a[i], at / i, 1, detail::kMaxHiddenWidth));
  return out;
}

// The weights and biases of an MLP, in 64 bits: a few 100000-wide layers overflow an int.
std::int64_t parameter_count(std::int64_t input, const std::vector<int>& hidden, std::int64_t output) {
  std::int64_t count = 0, in = input;
  for (const int width : hidden) {
    count += (in + 1) * width;
    in = width;
  }
  return count + (in + 1) * output;
}

// Both networks must fit in memory; the critic is counted as DDPG's Q(s, a), the larger of the two critics.
void check_network_sizes(const NetworkSpec& n, const EnvDims& dims, const Where& at) {
  const auto check = [&](const char* key, const std::vector<int>& hidden, std::int64_t input, std::int64_t output) {
    const std::int64_t count = parameter_count(input, hidden, output);
    if (count > detail::kMaxNetworkParameters)
      detail::fail(at / key, json(hidden), "network too large: " + std::to_string(count) + " weights and biases",
                   "at most " + std::to_string(detail::kMaxNetworkParameters) + " per network");
  };
  check("actor_hidden", n.actor_hidden, dims.obs_dim, dims.action_dim);
  check("critic_hidden", n.critic_hidden, std::int64_t{dims.obs_dim} + dims.action_dim, 1);
}

void parse_network(const json& v, const Where& at, NetworkSpec& out) {
  ObjectReader r(v, at);
  if (const json* h = r.find("actor_hidden")) out.actor_hidden = parse_hidden(*h, r.at("actor_hidden"));
  if (const json* h = r.find("critic_hidden")) out.critic_hidden = parse_hidden(*h, r.at("critic_hidden"));
  r.name("activation", out.activation, detail::activation_names());
  detail::read_fields(r, out, detail::network_fields());
  r.finish("network");
}

void parse_transfer(const json& v, const Where& at, TransferSpec& out) {
  ObjectReader r(v, at);
  r.name("method", out.method, detail::method_names());
  ObjectReader e(or_null(r.find("ewc")), at / "ewc");
  detail::read_fields(e, out, detail::ewc_fields());
  e.finish("ewc");
  detail::read_fields(r, out, detail::transfer_fields());
  r.finish("transfer");
  // Canonical form: what does not affect the run takes its default (PROTOCOL.md).
  const TransferSpec defaults;
  if (out.method != TransferMethod::ewc) {
    out.ewc_beta = defaults.ewc_beta;
    out.ewc_eta = defaults.ewc_eta;
    out.ewc_fisher_beta = defaults.ewc_fisher_beta;
  }
  if (out.method == TransferMethod::none) {
    out.reset_batch_norm = defaults.reset_batch_norm;
    out.reset_adam = defaults.reset_adam;
    out.ungated_bn_statistics = defaults.ungated_bn_statistics;
  }
}

StageEntry parse_stage_entry(const json& v, const Where& at) {
  const auto e = stage_entry_from_text(detail::read_string(v, at));
  if (!e) detail::fail(at, v, "bad stage entry", "\"group\", \"group.state\" or \"group.action\"");
  return *e;
}

TriggerSpec parse_trigger(const json& v, const Where& at) {
  ObjectReader r(v, at);
  TriggerSpec t;
  r.name("kind", t.kind, detail::trigger_names());
  if (t.kind == TriggerKind::intrinsic_motivation) {
    detail::read_fields(r, t, detail::intrinsic_fields());
  } else if (const json* e = r.find("episodes")) {
    const json& a = detail::read_array(*e, at / "episodes");
    for (std::size_t i = 0; i < a.size(); ++i) t.episodes.push_back(detail::read_int(a[i], at / "episodes" / i, 1, INT_MAX));
  }
  r.finish(std::string(detail::name_of(t.kind, detail::trigger_names())) + " trigger");
  return t;
}

// Checks a fixed_episodes trigger against the plan and the budget.
void check_fixed_episodes(const JobSpec& spec, const Where& at) {
  const auto& episodes = spec.development.trigger.episodes;
  const std::size_t transfers = spec.development.plan.size() - 1;
  if (episodes.size() != transfers)
    detail::fail(at, json(episodes), "one transfer episode per stage after stage 0 is needed",
                 std::to_string(transfers) + " episodes (the plan has " + std::to_string(transfers + 1) + " stages)");
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    if (i > 0 && episodes[i] <= episodes[i - 1])
      detail::fail(at / i, json(episodes[i]), "transfer episodes must be strictly increasing",
                   "an episode > " + std::to_string(episodes[i - 1]));
    if (episodes[i] >= spec.budget.learning_episodes)
      detail::fail(at / i, json(episodes[i]), "transfer at or after the last learning episode",
                   "an episode < learning_episodes (" + std::to_string(spec.budget.learning_episodes) + ")");
  }
}

void parse_development(const json& v, const Where& at, int action_dim, JobSpec& spec) {
  ObjectReader r(v, at);
  DevelopmentSpec d;
  d.pi_plus.assign(action_dim, 0.0);
  if (const json* plan = r.find("plan")) {
    const Where pat = at / "plan";
    const json& stages = detail::read_array(*plan, pat);
    for (std::size_t k = 0; k < stages.size(); ++k) {
      const json& entries = detail::read_array(stages[k], pat / k);
      Stage stage;
      for (std::size_t i = 0; i < entries.size(); ++i) stage.push_back(parse_stage_entry(entries[i], pat / k / i));
      d.plan.push_back(std::move(stage));
    }
  }
  if (const json* pp = r.find("pi_plus")) {
    const Where pat = at / "pi_plus";
    const detail::RealRange range{-1.0, 1.0};
    if (pp->is_number()) {
      d.pi_plus.assign(action_dim, detail::read_real(*pp, pat, range));
    } else if (pp->is_array()) {
      if (pp->size() != static_cast<std::size_t>(action_dim))
        detail::fail(pat, *pp, "pi_plus needs one value per action dim",
                     std::to_string(action_dim) + " numbers (the env's action_dim) or a single number");
      for (std::size_t i = 0; i < pp->size(); ++i) d.pi_plus[i] = detail::read_real((*pp)[i], pat / i, range);
    } else {
      detail::fail(pat, *pp, "wrong type", "a number in [-1, 1] or an array of " + std::to_string(action_dim));
    }
  }
  r.boolean("informed", d.informed);
  if (const json* t = r.find("trigger")) d.trigger = parse_trigger(*t, at / "trigger");
  r.finish("development");

  const bool no_dl = spec.transfer.method == TransferMethod::none;
  if (!no_dl || !d.plan.empty()) {  // a plan given with method none is checked too, then dropped
    JobSpec checked = spec;
    checked.development = std::move(d);
    if (no_dl) checked.transfer.method = TransferMethod::initialization;
    resolve_plan(checked, *at.source);  // throws on a plan that does not fit the env
    if (checked.development.trigger.kind == TriggerKind::fixed_episodes)
      check_fixed_episodes(checked, at / "trigger" / "episodes");
    d = std::move(checked.development);
  }
  if (no_dl) {  // canonical: no-DL jobs carry the default development section (written as null)
    spec.development = DevelopmentSpec{};
    spec.development.pi_plus.assign(action_dim, 0.0);
    return;
  }
  spec.development = std::move(d);
  for (auto& stage : spec.development.plan) stage = normalize_stage(stage);
}

int read_spec_version(const json* v, const Where& at) {
  if (!v) return kJobSpecVersion;  // absent: the newest version
  const std::string expected = "an integer in [" + std::to_string(kOldestJobSpecVersion) + ", " +
                               std::to_string(kJobSpecVersion) + "] (the versions this build reads)";
  if (!v->is_number_integer() && !v->is_number_unsigned()) detail::fail(at, *v, "unsupported spec_version", expected);
  const std::int64_t version = v->get<std::int64_t>();
  if (version < kOldestJobSpecVersion || version > kJobSpecVersion)
    detail::fail(at, *v, "unsupported spec_version", expected);
  return static_cast<int>(version);
}

}  // namespace

JobSpec default_job_spec(int spec_version) {
  JobSpec spec;
  if (spec_version < 2) spec.algorithm.ddpg.inverting_grad = false;
  return spec;
}

const char* algorithm_name(Algorithm a) { return detail::name_of(a, detail::algorithm_names()); }
const char* transfer_method_name(TransferMethod m) { return detail::name_of(m, detail::method_names()); }

JobSpec parse_job_spec(const json& j, const std::string& source_name) {
  const Where root{&source_name, ""};
  ObjectReader top(j, root, /*null_is_empty=*/false);
  const json* version = top.find("spec_version");
  const json* env = top.find("env");
  const json* algorithm = top.find("algorithm");
  const json* network = top.find("network");
  const json* development = top.find("development");
  const json* transfer = top.find("transfer");
  const json* seed = top.find("seed");
  const json* budget = top.find("budget");
  top.finish("the job spec");  // a misspelt section is reported before anything inside it

  JobSpec spec = default_job_spec(read_spec_version(version, root / "spec_version"));
  const CatalogueEntry& entry = parse_env(or_null(env), root / "env", spec.env);
  parse_algorithm(or_null(algorithm), root / "algorithm", spec.algorithm);
  if (spec.algorithm.name != Algorithm::ddpg) spec.algorithm.ddpg = {};  // a version's defaults touch the chosen only
  parse_network(or_null(network), root / "network", spec.network);
  parse_transfer(or_null(transfer), root / "transfer", spec.transfer);
  if (seed) spec.seed = detail::read_unsigned(*seed, root / "seed", detail::kMaxSeed);
  ObjectReader b(or_null(budget), root / "budget");
  detail::read_fields(b, spec.budget, detail::budget_fields());
  b.finish("budget");
  const EnvDims dims = resolved_dims(entry, spec.env.params);
  check_network_sizes(spec.network, dims, root / "network");
  parse_development(or_null(development), root / "development", dims.action_dim, spec);
  return spec;
}

JobSpec load_job_spec(const std::string& path) {
  const std::string text = util::read_text_file(path, "the job spec");
  return parse_job_spec(parse_json(text, {path, "a JSON object"}), path);
}

}  // namespace sprout::protocol
