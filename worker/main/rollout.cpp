#include "rollout.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "cli_support.hpp"
#include "sprout/util/error.hpp"
#include "sprout/util/files.hpp"
#include "sprout/util/rng.hpp"

namespace sprout::worker {
namespace {

// The values of one text (separated by whitespace or commas); nullopt and the bad token on a non-number.
struct ParsedValues {
  std::vector<double> values;
  std::string bad_token;  // non-empty when a token is not a finite number
};
ParsedValues parse_values(const std::string& text) {
  ParsedValues out;
  std::string token;
  std::string spaced = text;
  for (char& c : spaced)
    if (c == ',') c = ' ';
  std::istringstream words(spaced);
  while (words >> token) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(token.c_str(), &end);
    if (end != token.c_str() + token.size() || errno == ERANGE || !std::isfinite(v)) {
      out.bad_token = token;
      return out;
    }
    out.values.push_back(v);
  }
  return out;
}

class ConstantSource final : public ActionSource {
 public:
  ConstantSource(std::vector<double> action, std::string description)
      : action_(std::move(action)), description_(std::move(description)) {}
  std::span<const double> next() override { return action_; }
  std::string describe() const override { return description_; }

 private:
  std::vector<double> action_;
  std::string description_;
};

class RandomSource final : public ActionSource {
 public:
  RandomSource(std::uint64_t seed, int action_dim, std::string description)
      : rng_(seed), action_(static_cast<std::size_t>(action_dim)), description_(std::move(description)) {}
  std::span<const double> next() override {
    for (double& a : action_) a = rng_.uniform(-1.0, 1.0);
    return action_;
  }
  std::string describe() const override { return description_; }

 private:
  util::Rng rng_;
  std::vector<double> action_;
  std::string description_;
};

class FileSource final : public ActionSource {
 public:
  FileSource(const std::string& path, int action_dim) : path_(path) {
    std::istringstream in(util::read_text_file(path, "action file"));
    std::string line;
    for (int line_no = 1; std::getline(in, line); ++line_no) {
      const auto first = line.find_first_not_of(" \t\r,");
      if (first == std::string::npos || line[first] == '#') continue;
      ParsedValues parsed = parse_values(line);
      const std::string where = "line " + std::to_string(line_no);
      if (!parsed.bad_token.empty())
        throw util::InputError("not a finite number in action file",
                               {path, where, "\"" + parsed.bad_token + "\"", "numbers separated by spaces or commas"});
      if (static_cast<int>(parsed.values.size()) != action_dim)
        throw util::InputError("wrong action vector length in action file",
                               {path, where, std::to_string(parsed.values.size()) + " values",
                                std::to_string(action_dim) + " values (the env's action_dim)"});
      actions_.push_back(std::move(parsed.values));
    }
  }
  std::span<const double> next() override { return actions_.at(next_++); }
  std::optional<int> length() const override { return static_cast<int>(actions_.size()); }
  std::string describe() const override { return path_; }

 private:
  std::string path_;
  std::vector<std::vector<double>> actions_;
  std::size_t next_ = 0;
};

class AgentSource final : public ActionSource {
 public:
  AgentSource(agents::Agent& agent, std::string description) : agent_(agent), description_(std::move(description)) {}
  void begin(std::span<const double> obs, double reset_reward) override { agent_.begin_episode(obs, reset_reward, false); }
  std::span<const double> next() override { return agent_.act(); }
  void observe(double reward, std::span<const double> obs, bool terminated) override {
    agent_.observe(reward, obs, terminated);
  }
  void end() override { agent_.end_episode(); }
  std::string describe() const override { return description_; }

 private:
  agents::Agent& agent_;
  std::string description_;
};

const char* kActionsExpected = "zero, const:V, const:V1,...,Vn, random:SEED or a readable file of action vectors";

}  // namespace

std::unique_ptr<ActionSource> parse_action_source(const std::string& text, int action_dim) {
  if (text == "zero")
    return std::make_unique<ConstantSource>(std::vector<double>(static_cast<std::size_t>(action_dim), 0.0), "zero");
  if (text.rfind("const:", 0) == 0) {
    const ParsedValues parsed = parse_values(text.substr(6));
    const std::size_t n = parsed.values.size();
    if (!parsed.bad_token.empty() || (n != 1 && n != static_cast<std::size_t>(action_dim)))
      throw util::InputError("bad constant action", {"", "--actions", text,
                                                     "const:V or const:V1,...,Vn with " + std::to_string(action_dim) +
                                                         " finite numbers"});
    std::vector<double> action =
        n == 1 ? std::vector<double>(static_cast<std::size_t>(action_dim), parsed.values[0]) : parsed.values;
    return std::make_unique<ConstantSource>(std::move(action), text);
  }
  if (text.rfind("random:", 0) == 0) {
    const std::string seed = text.substr(7);
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(seed.c_str(), &end, 10);
    if (seed.empty() || seed[0] == '-' || end != seed.c_str() + seed.size() || errno == ERANGE)
      throw util::InputError("bad random action seed", {"", "--actions", text, "random:SEED with SEED an integer >= 0"});
    return std::make_unique<RandomSource>(v, action_dim, text);
  }
  if (!std::ifstream(text))
    throw util::InputError("neither a known form nor a readable file", {"", "--actions", text, kActionsExpected});
  return std::make_unique<FileSource>(text, action_dim);
}

std::unique_ptr<ActionSource> agent_source(agents::Agent& agent, std::string description) {
  return std::make_unique<AgentSource>(agent, std::move(description));
}

RolloutSummary roll_out(envs::Env& env, ActionSource& source, std::uint64_t env_seed, std::optional<int> max_steps,
                        double gamma, const StepObserver& observer) {
  if (max_steps && source.length() && *source.length() < *max_steps)
    throw util::InputError("the action file is shorter than the rollout",
                           {source.describe(), "", std::to_string(*source.length()) + " action lines",
                            "at least " + std::to_string(*max_steps) + " (--steps)"});
  RolloutSummary out;
  const auto obs = env.reset(env_seed);
  out.reset_reward = env.reset_reward();
  out.discounted_return = out.reset_reward;
  source.begin(obs, out.reset_reward);
  if (observer) observer(0, {}, nullptr);
  const std::optional<int> limit = max_steps ? max_steps : source.length();
  double discount = 1.0;
  while (!limit || out.steps < *limit) {
    const std::span<const double> action = source.next();
    const envs::StepResult& r = env.step(action);
    ++out.steps;
    if (!r.diverged)
      for (double v : r.observation)
        if (!std::isfinite(v)) {
          out.diverged = "non-finite observation at step " + std::to_string(out.steps);
          break;
        }
    if (r.diverged) out.diverged = *r.diverged;
    if (observer) observer(out.steps, action, &r);
    if (out.diverged) return out;
    out.return_ += r.reward;
    discount *= gamma;
    out.discounted_return += discount * r.reward;
    source.observe(r.reward, r.observation, r.terminated);
    if (r.terminated || r.truncated) {
      out.terminated = r.terminated;
      out.truncated = r.truncated;
      break;
    }
  }
  source.end();
  return out;
}

}  // namespace sprout::worker
