#include "sprout/agents/factory.hpp"

#include "sprout/agents/ddpg.hpp"
#include "sprout/agents/dummy_agent.hpp"
#include "sprout/agents/nfac.hpp"

namespace sprout::agents {

std::unique_ptr<Agent> make_agent(const protocol::JobSpec& spec, int obs_dim, int action_dim, StagedDims dims) {
  switch (spec.algorithm.name) {
    case protocol::Algorithm::ddpg: return std::make_unique<Ddpg>(spec, obs_dim, action_dim, std::move(dims));
    case protocol::Algorithm::nfac: return std::make_unique<Nfac>(spec, obs_dim, action_dim, std::move(dims));
    case protocol::Algorithm::dummy: return std::make_unique<DummyAgent>(spec, obs_dim, action_dim);
  }
  return nullptr;
}

}  // namespace sprout::agents
