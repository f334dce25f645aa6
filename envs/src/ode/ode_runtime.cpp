#include "ode/ode_runtime.hpp"

#include <ode/ode.h>
#include <spdlog/spdlog.h>

#include <cstdarg>
#include <cstdio>
#include <mutex>
#include <string>

#include "sprout/envs/ode_types.hpp"

namespace sprout::envs::ode {
namespace {

std::string format_ode(const char* fmt, va_list ap) {
  char buffer[1024];
  std::vsnprintf(buffer, sizeof buffer, fmt, ap);
  return buffer;
}

// dError: ODE would call exit(1) after the handler returns, so the handler must not return.
void on_error(int code, const char* fmt, va_list ap) {
  throw OdeError("ODE error " + std::to_string(code) + ": " + format_ode(fmt, ap));
}

// dDebug (failed internal or user assertions): ODE would abort() after the handler returns.
void on_debug(int code, const char* fmt, va_list ap) {
  throw OdeError("ODE assertion " + std::to_string(code) + ": " + format_ode(fmt, ap));
}

// dMessage: informational (e.g. an LCP warning); the reference printed it and went on, so do we.
void on_message(int code, const char* fmt, va_list ap) {
  spdlog::debug("ODE message {}: {}", code, format_ode(fmt, ap));
}

void init_process() {
  if (dInitODE2(0) == 0) throw util::Error("ODE initialisation failed (dInitODE2)");
  if (dCheckConfiguration("ODE_double_precision") == 0)
    throw util::Error("ODE is not the double-precision build the envs need",
                      {"", "ODE configuration", dGetConfiguration(), "ODE_double_precision"});
  dSetErrorHandler(&on_error);
  dSetDebugHandler(&on_debug);
  dSetMessageHandler(&on_message);
}

}  // namespace

void ensure_ready() {
  static std::once_flag once;
  std::call_once(once, init_process);
  thread_local bool thread_ready = false;
  if (!thread_ready) {
    if (dAllocateODEDataForThread(dAllocateMaskAll) == 0)
      throw util::Error("ODE could not allocate its per-thread data (dAllocateODEDataForThread)");
    thread_ready = true;
  }
}

}  // namespace sprout::envs::ode
