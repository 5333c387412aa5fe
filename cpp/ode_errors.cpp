#include "ode_errors.hpp"

#include <ode/ode.h>

#include <cstdarg>
#include <cstdio>
#include <mutex>

namespace evohum {
namespace {

std::string format_message(int errnum, const char* kind, const char* msg, va_list ap) {
  char buffer[1024];
  std::vsnprintf(buffer, sizeof(buffer), msg, ap);
  return std::string("ODE ") + kind + " " + std::to_string(errnum) + ": " + buffer;
}

void throw_error(int errnum, const char* msg, va_list ap) {
  throw OdeError(format_message(errnum, "error", msg, ap));
}

void throw_debug(int errnum, const char* msg, va_list ap) {
  throw OdeError(format_message(errnum, "internal error", msg, ap));
}

// ODE's messages are warnings (e.g. "LCP internal error"); they do not stop the
// step. Silence them: instability is detected from the state instead.
void ignore_message(int, const char*, va_list) {}

}  // namespace

void ensure_ode_initialised() {
  static std::once_flag once;
  std::call_once(once, [] {
    dSetErrorHandler(throw_error);
    dSetDebugHandler(throw_debug);
    dSetMessageHandler(ignore_message);
    dInitODE2(0);
  });
  // Per-thread ODE data; cheap when already allocated for this thread.
  dAllocateODEDataForThread(dAllocateMaskAll);
}

std::string ode_version() {
#ifdef dODE_VERSION
  return dODE_VERSION;
#else
  return "unknown";
#endif
}

std::string ode_configuration() {
  ensure_ode_initialised();
  return dGetConfiguration();
}

void trigger_ode_debug_error(const std::string& message) {
  ensure_ode_initialised();
  dDebug(0, "%s", message.c_str());
  throw OdeError("unreachable");  // dDebug never returns
}

}  // namespace evohum
