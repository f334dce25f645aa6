#pragma once
// Builds the agent a job spec names.
#include <memory>

#include "sprout/agents/agent.hpp"
#include "sprout/agents/development.hpp"
#include "sprout/protocol/job_spec.hpp"

namespace sprout::agents {

// The agent of spec.algorithm for an env of these dims; `dims` gives each dim's stage (ignored for the
// no-DL method `none`).
std::unique_ptr<Agent> make_agent(const protocol::JobSpec& spec, int obs_dim, int action_dim, StagedDims dims);

}  // namespace sprout::agents
