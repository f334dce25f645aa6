#include "job_fields.hpp"

#include <climits>
#include <limits>

namespace sprout::protocol::detail {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
// Bounds shared by several fields (PROTOCOL.md lists them per field).
constexpr RealRange kRate{0.0, 1.0, true, false};      // learning rates: (0, 1]
constexpr RealRange kDiscount{0.0, 1.0, false, true};  // gamma, Adam betas: [0, 1)
}  // namespace

const FieldTable<DdpgSpec>& ddpg_fields() {
  using S = DdpgSpec;
  static const FieldTable<S> t{
      {{"alpha_actor", &S::alpha_actor, kRate},
       {"alpha_critic", &S::alpha_critic, kRate},
       {"gamma", &S::gamma, kDiscount},
       {"tau", &S::tau, {0.0, 1.0, true, false}},
       {"noise_sigma", &S::noise_sigma, {0.0, 10.0}},
       {"ou_theta", &S::ou_theta, {0.0, 1000.0}},
       {"ou_dt", &S::ou_dt, {0.0, 1000.0, true, false}},
       {"adam_beta1", &S::adam_beta1, kDiscount},
       {"adam_beta2", &S::adam_beta2, kDiscount}},
      {{"minibatch", &S::minibatch, 1, 1 << 20},
       {"replay_capacity", &S::replay_capacity, 1, 1000000000},
       {"warmup", &S::warmup, 0, 1000000000},
       {"force_more_update", &S::force_more_update, 0, 1000}},
      {{"reset_replay_at_transfer", &S::reset_replay_at_transfer}, {"inverting_grad", &S::inverting_grad}}};
  return t;
}

const FieldTable<NfacSpec>& nfac_fields() {
  using S = NfacSpec;
  static const FieldTable<S> t{
      {{"alpha_actor", &S::alpha_actor, kRate},
       {"alpha_critic", &S::alpha_critic, kRate},
       {"gamma", &S::gamma, kDiscount},
       {"lambda", &S::lambda, {-kInf, 1.0}},
       {"noise_sigma", &S::noise_sigma, {0.0, 10.0, true, false}}},
      {{"fitted_iterations", &S::fitted_iterations, 1, 10000},
       {"critic_steps", &S::critic_steps, 1, 10000},
       {"actor_steps", &S::actor_steps, 1, 10000}},
      {{"gae", &S::gae},
       {"update_critic_first", &S::update_critic_first},
       {"update_delta_neg", &S::update_delta_neg},
       {"vnn_from_scratch", &S::vnn_from_scratch}}};
  return t;
}

const FieldTable<DummyAgentSpec>& dummy_fields() {
  using S = DummyAgentSpec;
  constexpr bool late = true;
  static const FieldTable<S> t{{{"tau", &S::tau, {0.0, kInf, true, false}, late},
                                {"seed_sd", &S::seed_sd, {0.0, kInf}, late},
                                {"episode_sd", &S::episode_sd, {0.0, kInf}, late}},
                               {{"sleep_ms", &S::sleep_ms, 0, 3600000},
                                {"fail_at", &S::fail_at, -1, INT_MAX},
                                {"diverge_at", &S::diverge_at, -1, INT_MAX}},
                               {},
                               {{"quality", &S::quality, {-S::kMaxQuality, S::kMaxQuality}}}};
  return t;
}

const FieldTable<NetworkSpec>& network_fields() {
  using S = NetworkSpec;
  static const FieldTable<S> t{{{"init_std", &S::init_std, {0.0, 10.0, true, false}}},
                               {},
                               {{"actor_input_batch_norm", &S::actor_input_batch_norm}}};
  return t;
}

const FieldTable<TriggerSpec>& intrinsic_fields() {
  using S = TriggerSpec;
  static const FieldTable<S> t{{}, {{"sm", &S::sm, 1, 1000000}, {"wi", &S::wi, 1, 1000000}}, {}};
  return t;
}

const FieldTable<TransferSpec>& ewc_fields() {
  using S = TransferSpec;
  static const FieldTable<S> t{{{"beta", &S::ewc_beta, {0.0, kInf}},
                                {"eta", &S::ewc_eta, {-kInf, 1.0}},
                                {"fisher_beta", &S::ewc_fisher_beta, {0.0, 1.0}}},
                               {},
                               {}};
  return t;
}

const FieldTable<TransferSpec>& transfer_fields() {
  using S = TransferSpec;
  static const FieldTable<S> t{
      {},
      {{"ramp_episodes", &S::ramp_episodes, 0, 1000000, /*late=*/true}},
      {{"reset_batch_norm", &S::reset_batch_norm},
       {"reset_adam", &S::reset_adam},
       {"ungated_bn_statistics", &S::ungated_bn_statistics, true},
       {"ramp_stochastic", &S::ramp_stochastic, true}}};
  return t;
}

const FieldTable<BudgetSpec>& budget_fields() {
  using S = BudgetSpec;
  static const FieldTable<S> t{
      {}, {{"learning_episodes", &S::learning_episodes, 1, 100000000}, {"test_episodes", &S::test_episodes, 0, 10000}}, {}};
  return t;
}

const NameTable<Algorithm>& algorithm_names() {
  static const NameTable<Algorithm> t{{"ddpg", Algorithm::ddpg}, {"nfac", Algorithm::nfac}, {"dummy", Algorithm::dummy}};
  return t;
}

const NameTable<DdpgNoise>& noise_names() {
  static const NameTable<DdpgNoise> t{{"ou", DdpgNoise::ornstein_uhlenbeck},
                                      {"truncated_gaussian", DdpgNoise::truncated_gaussian}};
  return t;
}

const NameTable<HiddenActivation>& activation_names() {
  static const NameTable<HiddenActivation> t{{"leaky_relu", HiddenActivation::leaky_relu},
                                             {"tanh", HiddenActivation::tanh},
                                             {"relu", HiddenActivation::relu},
                                             {"linear", HiddenActivation::linear}};
  return t;
}

const NameTable<TriggerKind>& trigger_names() {
  static const NameTable<TriggerKind> t{{"intrinsic_motivation", TriggerKind::intrinsic_motivation},
                                        {"fixed_episodes", TriggerKind::fixed_episodes}};
  return t;
}

const NameTable<TransferMethod>& method_names() {
  static const NameTable<TransferMethod> t{{"none", TransferMethod::none},
                                           {"initialization", TransferMethod::initialization},
                                           {"ewc", TransferMethod::ewc}};
  return t;
}

}  // namespace sprout::protocol::detail
