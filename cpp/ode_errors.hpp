// ODE reports errors through process-wide handlers whose defaults call abort()/exit().
// evohum installs handlers that throw OdeError instead, so a bad call becomes a
// Python exception rather than a dead interpreter.
#pragma once
#include <stdexcept>
#include <string>

namespace evohum {

class OdeError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Initialise ODE once per process (idempotent) and install the throwing handlers.
// Must be called before any other ODE call; every evohum entry point does.
void ensure_ode_initialised();

// ODE's version and build configuration string, for provenance in result files.
std::string ode_version();
std::string ode_configuration();

// Raise an ODE error through ODE's own reporting path (dDebug). Used by tests to
// prove the handler turns it into an exception.
[[noreturn]] void trigger_ode_debug_error(const std::string& message);

}  // namespace evohum
