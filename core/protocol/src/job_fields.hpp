#pragma once
// The job spec's scalar fields as tables (internal): JSON key, struct member, bounds. Reading and writing go
// through the same tables, so the two cannot disagree on a key or a type.
#include <optional>
#include <vector>

#include "sprout/protocol/json_read.hpp"
#include "sprout/protocol/job_spec.hpp"

namespace sprout::protocol::detail {

template <class S>
struct FieldTable {
  struct Real {
    const char* key;
    double S::*member;
    RealRange range;
    // Added after spec version 1: left out of the canonical form while it holds its default, so older job ids stay
    // valid (PROTOCOL.md 1.3 rule 7).
    bool late = false;
  };
  // A real with no default: absent means unset, and it is written only when set (a late field by nature).
  struct OptionalReal {
    const char* key;
    std::optional<double> S::*member;
    RealRange range;
  };
  struct Int {
    const char* key;
    int S::*member;
    int lo;
    int hi;
    bool late = false;  // as Real::late
  };
  struct Bool {
    const char* key;
    bool S::*member;
    // Added after spec version 1: left out of the canonical form while false, so older job ids stay valid.
    bool omitted_when_false = false;
  };
  std::vector<Real> reals;
  std::vector<Int> ints;
  std::vector<Bool> bools;
  std::vector<OptionalReal> optional_reals = {};
};

// Reads every field of `table` present in `reader` into `out` (absent fields keep their value).
template <class S>
void read_fields(ObjectReader& reader, S& out, const FieldTable<S>& table) {
  for (const auto& f : table.reals) reader.real(f.key, out.*f.member, f.range);
  for (const auto& f : table.ints) reader.integer(f.key, out.*f.member, f.lo, f.hi);
  for (const auto& f : table.bools) reader.boolean(f.key, out.*f.member);
  for (const auto& f : table.optional_reals)
    if (const json* v = reader.find(f.key)) out.*f.member = read_real(*v, reader.at(f.key), f.range);
}

// Writes every field of `table` into the object `out` (but late ones at their default, and unset optional ones):
// reals as JSON reals, ints as JSON integers.
template <class S>
void write_fields(json& out, const S& in, const FieldTable<S>& table) {
  static const S defaults{};
  for (const auto& f : table.reals)
    if (!f.late || in.*f.member != defaults.*f.member) out[f.key] = static_cast<double>(in.*f.member);
  for (const auto& f : table.ints)
    if (!f.late || in.*f.member != defaults.*f.member) out[f.key] = static_cast<int>(in.*f.member);
  for (const auto& f : table.bools)
    if (in.*f.member || !f.omitted_when_false) out[f.key] = static_cast<bool>(in.*f.member);
  for (const auto& f : table.optional_reals)
    if (in.*f.member) out[f.key] = static_cast<double>(*(in.*f.member));
}

const FieldTable<DdpgSpec>& ddpg_fields();
const FieldTable<NfacSpec>& nfac_fields();
const FieldTable<DummyAgentSpec>& dummy_fields();
const FieldTable<NetworkSpec>& network_fields();       // without actor_hidden, critic_hidden, activation
const FieldTable<TriggerSpec>& intrinsic_fields();     // sm, wi
const FieldTable<TransferSpec>& ewc_fields();          // the "ewc" object: beta, eta, fisher_beta
const FieldTable<TransferSpec>& transfer_fields();     // reset_batch_norm, reset_adam, ungated_bn_statistics, ramp
const FieldTable<BudgetSpec>& budget_fields();

const NameTable<Algorithm>& algorithm_names();
const NameTable<DdpgNoise>& noise_names();
const NameTable<HiddenActivation>& activation_names();
const NameTable<TriggerKind>& trigger_names();
const NameTable<TransferMethod>& method_names();

inline constexpr int kMaxHiddenLayers = 16;
inline constexpr int kMaxHiddenWidth = 100000;
// Weights and biases of one network. A job holds several copies of each (gradients, Adam's moments, a target
// network, EWC's Fisher and anchor) at 8 bytes a parameter: 10^7 is under a gigabyte in all.
inline constexpr std::int64_t kMaxNetworkParameters = 10'000'000;
inline constexpr std::uint64_t kMaxSeed = (std::uint64_t{1} << 53) - 1;  // exact in every JSON implementation

}  // namespace sprout::protocol::detail
