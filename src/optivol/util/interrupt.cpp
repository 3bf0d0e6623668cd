#include "optivol/util/interrupt.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>

#include "optivol/error.h"

namespace optivol {

namespace {
std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "the handler's store must be lock-free");

extern "C" void on_signal(int sig) {
  g_signal.store(sig, std::memory_order_relaxed);
  std::signal(sig, SIG_DFL);  // a second Ctrl-C ends the process at once
}
}  // namespace

void install_interrupt_handlers() {
  struct sigaction sa = {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

namespace {
// The message the abort handler writes, made when the guard is (the handler
// only calls write and _exit: async-signal-safe).
char g_abort_message[1024];
std::atomic<bool> g_abort_armed{false};

extern "C" void on_abort(int) {
  if (g_abort_armed.load(std::memory_order_relaxed)) {
    const ssize_t ignored = ::write(2, g_abort_message, std::strlen(g_abort_message));
    (void)ignored;
    ::_exit(1);
  }
  std::signal(SIGABRT, SIG_DFL);
  std::raise(SIGABRT);
}
}  // namespace

void install_abort_handler() {
  struct sigaction sa = {};
  sa.sa_handler = on_abort;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGABRT, &sa, nullptr);
}

AbortGuard::AbortGuard(const std::string& file, const char* library) {
  const std::string m = "optivol: error: " +
                        one_line(file + ": " + library +
                                 " aborted while reading it (a malformed file that the library asserts on; its "
                                 "message is above); nothing was written") +
                        "\n";
  std::snprintf(g_abort_message, sizeof g_abort_message, "%s", m.c_str());
  g_abort_armed = true;
}

AbortGuard::~AbortGuard() { g_abort_armed = false; }

int interrupt_signal() { return g_signal.load(std::memory_order_relaxed); }

void set_interrupt(int signal) { g_signal.store(signal, std::memory_order_relaxed); }

}  // namespace optivol
