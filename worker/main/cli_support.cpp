#include "cli_support.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/json_text.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"

namespace sprout::worker {

namespace {

// A whole-string real (strtod), or nullopt.
std::optional<double> parse_real(const std::string& text) {
  if (text.empty()) return std::nullopt;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE) return std::nullopt;
  return v;
}

}  // namespace

envs::EnvParams parse_env_params(const std::string& env_name, const std::vector<std::string>& items) {
  (void)envs::env_param_specs(env_name);  // an unknown env is reported before its parameters
  envs::EnvParams params;
  for (const std::string& item : items) {
    const auto eq = item.find('=');
    const std::string key = eq == std::string::npos ? "" : item.substr(0, eq);
    const std::string text = eq == std::string::npos ? "" : item.substr(eq + 1);
    std::optional<double> value = parse_real(text);
    if (text == "true") value = 1.0;
    if (text == "false") value = 0.0;
    if (key.empty() || !value)
      throw util::InputError("bad parameter of env " + env_name,
                             {"", "--param", item, "KEY=VALUE with VALUE a number, true or false"});
    params[key] = *value;
  }
  (void)envs::resolve_env_params(env_name, params);  // unknown key or value out of bounds -> InputError
  return params;
}

ojson json_real(double x) {
  if (std::isnan(x)) return "NaN";
  if (std::isinf(x)) return x > 0 ? "Infinity" : "-Infinity";
  return x;
}

ojson json_reals(std::span<const double> xs) {
  ojson a = ojson::array();
  for (double x : xs) a.push_back(json_real(x));
  return a;
}

LoadedResult load_result(const std::string& result_path, const std::optional<std::string>& job_path) {
  const std::string text = util::read_text_file(result_path, "result");
  LoadedResult out;
  out.result = protocol::parse_job_result(protocol::parse_json(text, {result_path, "a job result"}), result_path);
  if (job_path) {
    out.spec = protocol::load_job_spec(*job_path);
    out.spec_source = *job_path;
    const std::string id = protocol::job_id(out.spec);
    if (id != out.result.job_id)
      throw util::InputError("the job file is not the job of this result",
                             {*job_path, "", "job id " + id, "job id " + out.result.job_id + " (of " + result_path + ")"});
  } else if (out.result.spec) {
    out.spec = *out.result.spec;
    out.spec_source = result_path + " (spec field)";
  } else {
    throw util::InputError("the result has no job spec (written before results carried one)",
                           {result_path, "/spec", "absent", "--job JOB.json naming the job that produced it"});
  }
  return out;
}

runner::Policy parse_policy(const std::string& text) {
  if (text == "best") return runner::Policy::best;
  if (text == "final" || text == "last") return runner::Policy::final;  // "last": final's other name
  throw util::InputError("unknown policy", {"", "--policy", text, "best, or final (also called last)"});
}

CLI::CheckedTransformer policy_names() {
  return CLI::CheckedTransformer(
      std::map<std::string, std::string>{{"best", "best"}, {"final", "final"}, {"last", "final"}});
}

const protocol::ActorSnapshot& policy_actor(const protocol::JobResult& result, runner::Policy policy) {
  return policy == runner::Policy::best ? result.best_actor : result.final_actor;
}

}  // namespace sprout::worker
