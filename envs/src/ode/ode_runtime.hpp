#pragma once
// ODE's process-wide set-up, done once (std::call_once): dInitODE2, a check that the library is the double
// precision build the envs assume, and error/debug/message handlers. ODE errors and failed assertions become
// OdeError exceptions (ODE would otherwise exit or abort); informational messages are logged at debug level
// and execution goes on, as in the reference (which printed them).

namespace sprout::envs::ode {

// Initialises ODE for the process (once) and allocates ODE's per-thread data for the calling thread (once per
// thread). Throws util::Error if ODE is not the double-precision build. Thread-safe.
void ensure_ready();

}  // namespace sprout::envs::ode
