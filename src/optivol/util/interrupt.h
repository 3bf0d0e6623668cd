// Interruption (issue 15, part 4): SIGINT and SIGTERM during a render. The
// handler only records the signal (an atomic store: async-signal-safe); the
// tile loop (backend/cpu/tiles.h) starts no tile once it is set, the film's
// passes (render/passes.h) keep only whole passes, and the CLI then writes
// the image of the last complete pass of a progressive render, or nothing,
// and exits 128 + the signal. A second signal while the first is handled
// kills the process at once (the default action, restored by the handler).
#pragma once

#include <string>

namespace optivol {

// Installs the handlers for SIGINT and SIGTERM (the CLI's render command).
void install_interrupt_handlers();
// The signal that interrupted the process (0: none).
int interrupt_signal();
inline bool interrupted() { return interrupt_signal() != 0; }
// Sets or clears the flag as a signal would (tests; 0 clears).
void set_interrupt(int signal);

}  // namespace optivol
