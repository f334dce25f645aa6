#include "cli_support.hpp"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "sprout/protocol/job_json.hpp"
#include "sprout/protocol/result_json.hpp"
#include "sprout/util/error.hpp"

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

std::string read_text_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw util::InputError("cannot read " + what, {path, "", "", "a readable file"});
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw util::InputError("cannot read " + what, {path, "", "", "a readable file"});
  return text.str();
}

void write_atomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw util::Error("cannot write file", {path, "", "", "a writable path"});
    out << text;
    out.flush();
    if (!out) throw util::Error("cannot write file", {path, "", "", "a writable path with free space"});
  }
  std::filesystem::rename(tmp, path);
}

LoadedResult load_result(const std::string& result_path, const std::optional<std::string>& job_path) {
  const std::string text = read_text_file(result_path, "result");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw util::InputError("not valid JSON", {result_path, "", "", std::string("a job result (") + e.what() + ")"});
  }
  LoadedResult out;
  out.result = protocol::parse_job_result(j, result_path);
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
  if (text == "final") return runner::Policy::final;
  throw util::InputError("unknown policy", {"", "--policy", text, "best or final"});
}

const protocol::ActorSnapshot& policy_actor(const protocol::JobResult& result, runner::Policy policy) {
  return policy == runner::Policy::best ? result.best_actor : result.final_actor;
}

std::optional<std::string> find_program(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return std::nullopt;
  std::string dirs = path;
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', start), dirs.size());
    const std::string dir = end > start ? dirs.substr(start, end - start) : ".";
    const std::string candidate = dir + "/" + program;
    if (::access(candidate.c_str(), X_OK) == 0 && std::filesystem::is_regular_file(candidate)) return candidate;
    start = end + 1;
  }
  return std::nullopt;
}

}  // namespace sprout::worker
