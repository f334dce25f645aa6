#pragma once
// Development: which state and action dims are enabled, the stage counter and the transfer trigger
// (REFERENCE.md 7.4 and 8).
#include <vector>

#include "sprout/nn/types.hpp"
#include "sprout/util/state_archive_fwd.hpp"

namespace sprout::agents {

// For each obs dim and action dim, the stage at which it is enabled (0 = from the start).
// Dims that no stage names are 0.
struct StagedDims {
  std::vector<int> state_stage;
  std::vector<int> action_stage;
};

// The intrinsic-motivation rule on the scores since the last transfer, s_0..s_e (s_e the previous learning
// episode's discounted return): A = mean(s_e..s_{e-sm+1}), B = mean(s_{e-wi}..s_{e-wi-sm+1});
// true iff e >= sm + wi and A - B <= 0.
bool intrinsic_motivation_fires(const std::vector<double>& scores, int sm, int wi);

struct TriggerConfig {
  enum class Kind { intrinsic_motivation, fixed_episodes };
  Kind kind = Kind::intrinsic_motivation;
  int sm = 10;
  int wi = 20;
  std::vector<int> episodes;  // fixed_episodes: the learning episode that starts with stage k+1 enabled
};

class Development {
 public:
  // ramp_episodes > 0: a gradual transfer (TransferSpec::ramp_episodes); the gates below rise over that many
  // learning episodes instead of opening at once.
  Development(StagedDims dims, TriggerConfig trigger, int ramp_episodes = 0);

  // At the start of a learning episode: true when the trigger fires and something is left to enable.
  // The first call enables stage 0 (not a transfer) and returns false.
  bool should_transfer(int learning_episode);
  // Enables the next stage (dims with stage <= counter), counter += 1, empties the score list; `learning_episode`
  // is the first episode with the new stage (a ramp starts there).
  void transfer(int learning_episode = 0);
  // The previous learning episode's discounted training return.
  void record_score(double discounted_return) { scores_.push_back(discounted_return); }

  // The reference's rule: a transfer is allowed while some dim with stage <= counter + 1 is disabled.
  bool can_transfer() const;
  int counter() const { return counter_; }
  int transfers() const { return transfers_; }
  // DL theta (1 enabled, 0 disabled) of the state and action dims.
  const nn::Vector& state_theta() const { return state_theta_; }
  const nn::Vector& action_theta() const { return action_theta_; }
  // The gates at `learning_episode`: theta, but a dim a transfer opened at episode T has min(1, (e - T + 1) / K)
  // over its first K episodes (K = ramp_episodes; without a ramp, theta itself).
  nn::Vector state_gate(int learning_episode) const;
  nn::Vector action_gate(int learning_episode) const;
  int ramp_episodes() const { return ramp_episodes_; }
  const std::vector<double>& scores() const { return scores_; }
  // The stage, the gates and the trigger's scores, for checkpoints (dims and trigger come from the job).
  void save(util::StateWriter& out) const;
  void load(util::StateReader& in);

 private:
  template <class Archive, class Self>
  static void fields(Archive& a, Self& self);
  void check_loaded_dims(const util::StateReader& in) const;
  void enable_up_to(int stage, int learning_episode);
  nn::Vector gate(const nn::Vector& theta, const std::vector<int>& opened, int learning_episode) const;
  StagedDims dims_;
  TriggerConfig trigger_;
  int ramp_episodes_ = 0;
  nn::Vector state_theta_, action_theta_;
  std::vector<int> state_opened_, action_opened_;  // the learning episode a transfer opened each dim at (-1: stage 0)
  std::vector<double> scores_;
  int counter_ = 0;
  int transfers_ = 0;
  bool started_ = false;
};

}  // namespace sprout::agents
