// The canonical JSON form of job specs and the job id (the writing half of job_json.hpp).
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "job_fields.hpp"
#include "sprout/protocol/catalogue.hpp"
#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/plan.hpp"
#include "sprout/util/sha256.hpp"

namespace sprout::protocol {
namespace {

using detail::json;

json write_env(const EnvSpec& env) {
  json params = json::object();
  const CatalogueEntry* entry = find_catalogue_entry(env.name);
  for (const auto& [name, value] : env.params) {
    CatalogueParam::Kind kind = CatalogueParam::Kind::real;
    if (entry)
      for (const auto& p : entry->params)
        if (p.name == name) kind = p.kind;
    // A value that does not fit its kind is written as a real, so that the parser rejects it.
    const bool integral = std::isfinite(value) && std::floor(value) == value && std::fabs(value) < 9.0e15;
    if (kind == CatalogueParam::Kind::integer && integral)
      params[name] = static_cast<std::int64_t>(value);
    else if (kind == CatalogueParam::Kind::boolean && (value == 0.0 || value == 1.0))
      params[name] = value == 1.0;
    else
      params[name] = value;
  }
  return {{"name", env.name}, {"params", params}};
}

json write_algorithm(const AlgorithmSpec& a) {
  json params = json::object();
  switch (a.name) {
    case Algorithm::ddpg:
      detail::write_fields(params, a.ddpg, detail::ddpg_fields());
      params["noise"] = detail::name_of(a.ddpg.noise, detail::noise_names());
      break;
    case Algorithm::nfac: detail::write_fields(params, a.nfac, detail::nfac_fields()); break;
    case Algorithm::dummy: detail::write_fields(params, a.dummy, detail::dummy_fields()); break;
  }
  return {{"name", algorithm_name(a.name)}, {"params", params}};
}

json write_network(const NetworkSpec& n) {
  json out = json::object();
  out["actor_hidden"] = n.actor_hidden;
  out["critic_hidden"] = n.critic_hidden;
  out["activation"] = detail::name_of(n.activation, detail::activation_names());
  detail::write_fields(out, n, detail::network_fields());
  return out;
}

json write_development(const DevelopmentSpec& d) {
  json plan = json::array();
  for (const auto& stage : d.plan) {
    json entries = json::array();
    for (const auto& e : stage) entries.push_back(stage_entry_text(e));
    plan.push_back(std::move(entries));
  }
  json trigger = {{"kind", detail::name_of(d.trigger.kind, detail::trigger_names())}};
  if (d.trigger.kind == TriggerKind::intrinsic_motivation)
    detail::write_fields(trigger, d.trigger, detail::intrinsic_fields());
  else
    trigger["episodes"] = d.trigger.episodes;
  json out = {{"plan", plan}, {"informed", d.informed}, {"trigger", trigger}};
  if (!d.pi_plus.empty()) {  // empty: the default (0.0 per action dim), filled in by the parser
    json pi = json::array();
    for (double x : d.pi_plus) pi.push_back(x);
    out["pi_plus"] = pi;
  }
  return out;
}

json write_transfer(const TransferSpec& t) {
  json out = {{"method", transfer_method_name(t.method)}};
  if (t.method == TransferMethod::ewc) {
    json ewc = json::object();
    detail::write_fields(ewc, t, detail::ewc_fields());
    out["ewc"] = ewc;
  } else {
    out["ewc"] = nullptr;
  }
  detail::write_fields(out, t, detail::transfer_fields());
  return out;
}

// The spec as it is, in the JSON shape (no validation, no defaults beyond what is empty).
json write_raw(const JobSpec& s) {
  json j = json::object();
  j["spec_version"] = kCanonicalSpecVersion;  // every field is written: version 1 reads it as meant
  j["env"] = write_env(s.env);
  j["algorithm"] = write_algorithm(s.algorithm);
  j["network"] = write_network(s.network);
  j["development"] = s.transfer.method == TransferMethod::none ? json(nullptr) : write_development(s.development);
  j["transfer"] = write_transfer(s.transfer);
  j["seed"] = s.seed;
  json budget = json::object();
  detail::write_fields(budget, s.budget, detail::budget_fields());
  j["budget"] = budget;
  return j;
}

}  // namespace

JobSpec canonicalize(const JobSpec& spec) { return parse_job_spec(write_raw(spec), "<job spec>"); }

json to_json(const JobSpec& spec) { return write_raw(canonicalize(spec)); }

std::string canonical_text(const JobSpec& spec) { return canonical_dump(to_json(spec)); }

std::string job_id(const JobSpec& spec) { return util::sha256_hex(canonical_text(spec)).substr(0, 32); }

bool is_id_prefix(const std::string& text, std::size_t min_size) {
  return text.size() >= min_size && text.size() <= 32 &&
         std::all_of(text.begin(), text.end(), [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

std::string run_id(const JobSpec& spec) {
  JobSpec any_length = spec;
  any_length.budget.learning_episodes = 100000000;  // the largest valid budget, and a prefix: never a job id
  return util::sha256_hex("run " + canonical_text(any_length)).substr(0, 32);
}

}  // namespace sprout::protocol
