// WorkerProcess (worker_process.h): fork, a socket pair for the records, a
// pipe for the worker's stderr, poll on both.
#include "optivol/io/dicom/worker_process.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <mutex>

#include "optivol/bulk_allocator.h"
#include "optivol/error.h"

// A sanitizer's death callback (libFuzzer's writes a crash file for its
// current input): null outside sanitized builds.
extern "C" void __sanitizer_set_death_callback(void (*)(void)) __attribute__((weak));

namespace optivol {

namespace {

// Blocking I/O on the worker's side (nothing else to watch there).
bool write_all(int fd, const char* p, size_t n) {
  while (n) {
    const ssize_t w = ::send(fd, p, n, MSG_NOSIGNAL);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= size_t(w);
  }
  return true;
}
bool read_all(int fd, char* p, size_t n) {
  while (n) {
    const ssize_t r = ::read(fd, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= size_t(r);
  }
  return true;
}
bool send_record(int fd, char type, const std::string& bytes) {
  char head[9];
  head[0] = type;
  const uint64_t n = bytes.size();
  std::memcpy(head + 1, &n, 8);
  return write_all(fd, head, sizeof head) && write_all(fd, bytes.data(), bytes.size());
}

void close_fd(int& fd) {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

// The last non-empty line of s, without the "program: " prefix that glibc's
// assert puts first (program_invocation_short_name, a GNU extension), at
// most 400 characters.
std::string last_line(const std::string& s) {
  size_t end = s.size();
  while (end && (s[end - 1] == '\n' || s[end - 1] == '\r' || s[end - 1] == ' ')) --end;
  size_t begin = end ? s.rfind('\n', end - 1) : std::string::npos;
  begin = begin == std::string::npos ? 0 : begin + 1;
  std::string line = s.substr(begin, end - begin);
  // A sanitizer's report (sanitized builds) ends "==PID==ABORTING": its
  // SUMMARY line says what it was.
  if (line.size() > 2 && line.rfind("==", 0) == 0 && line.find("==ABORTING") != std::string::npos) {
    const size_t summary = s.rfind("\nSUMMARY: ", begin);
    if (summary != std::string::npos) {
      const size_t eol = s.find('\n', summary + 1);
      line = s.substr(summary + 1, (eol == std::string::npos ? s.size() : eol) - summary - 1);
    }
  }
  const std::string program = std::string(program_invocation_short_name) + ": ";  // what assert() puts first
  if (line.rfind(program, 0) == 0) line.erase(0, program.size());
  if (line.size() > 400) line = line.substr(0, 400) + "...";
  return line;
}

std::atomic<size_t> g_sanitizer_reports{0};
std::mutex g_report_mutex;
std::string g_last_report;

// AddressSanitizer's builds (the fuzz and asan presets): freed blocks stay
// mapped in ASan's quarantine (256 MiB unless ASAN_OPTIONS says
// quarantine_size_mb), across the worker's requests, and an allocation that
// fails is a report that maps memory of its own (its message buffer, the
// module list it names frames by). With only the memory limit as room
// (256 MiB in the fuzz targets) the quarantine used it up, and the report of
// GDCM's next allocation could not map: the worker died "Failed to mmap", or
// (clang's runtime) its second report waited forever on the first's lock,
// and the fuzz target timed out (docs/reliability.md). So a sanitized
// worker's room adds the quarantine and 64 MiB for the runtime's reports;
// what still hangs ends at the request's silence limit.
#if defined(__SANITIZE_ADDRESS__)
#define OPTIVOL_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define OPTIVOL_ASAN 1
#endif
#endif
size_t sanitizer_room() {
#ifdef OPTIVOL_ASAN
  size_t quarantine_mb = 256;
  if (const char* o = std::getenv("ASAN_OPTIONS")) {
    if (const char* q = std::strstr(o, "quarantine_size_mb=")) quarantine_mb = std::strtoull(q + 19, nullptr, 10);
  }
  return (quarantine_mb + 64) << 20;
#else
  return 0;
#endif
}

// The worker's address space may grow by the memory limit, no more (and,
// sanitized, the runtime's room).
void limit_address_space() {
  long pages = 0;
  if (FILE* f = std::fopen("/proc/self/statm", "r")) {
    if (std::fscanf(f, "%ld", &pages) != 1) pages = 0;
    std::fclose(f);
  }
  if (pages <= 0) return;
  const rlim_t now = rlim_t(pages) * rlim_t(::sysconf(_SC_PAGESIZE));
  rlimit r{};
  if (::getrlimit(RLIMIT_AS, &r) != 0) return;
  const rlim_t want = now + rlim_t(memory_limit()) + rlim_t(sanitizer_room());
  if (r.rlim_max != RLIM_INFINITY && want > r.rlim_max) return;
  r.rlim_cur = want;
  ::setrlimit(RLIMIT_AS, &r);
}

}  // namespace

WorkerProcess::~WorkerProcess() {
  if (m_pid > 0) {
    close_fd(m_socket);  // the worker reads the end and exits
    int status = 0;
    while (::waitpid(m_pid, &status, 0) < 0 && errno == EINTR) {
    }
  }
  close_fd(m_socket);
  close_fd(m_err);
}

void WorkerProcess::start() {
  int sv[2], err[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
    throw Error(std::string("cannot create a socket for the DICOM reader's process: ") + std::strerror(errno));
  if (::pipe2(err, O_CLOEXEC) != 0) {
    ::close(sv[0]);
    ::close(sv[1]);
    throw Error(std::string("cannot create a pipe for the DICOM reader's process: ") + std::strerror(errno));
  }
  const pid_t parent = ::getpid();
  m_pid = ::fork();
  if (m_pid < 0) {
    for (int fd : {sv[0], sv[1], err[0], err[1]}) ::close(fd);
    throw Error(std::string("cannot start the DICOM reader's process: ") + std::strerror(errno));
  }
  if (m_pid == 0) {
    ::close(sv[0]);
    ::close(err[0]);
    ::dup2(err[1], 2);
    ::close(err[1]);
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);  // nothing of the library's on stdout
    if (null >= 0) {
      ::dup2(null, 1);
      ::close(null);
    }
    m_socket = sv[1];
    m_err = -1;
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(0);
    // A library's abort or crash ends the worker as the signal would (no
    // handler of the parent's, the sanitizers' or libFuzzer's runs in it);
    // Ctrl-C is the parent's to act on.
    for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGILL, SIGFPE, SIGPIPE}) ::signal(sig, SIG_DFL);
    for (int sig : {SIGINT, SIGTERM}) ::signal(sig, SIG_IGN);
    // Under a fuzzer, a sanitizer report in the worker ends it with the
    // report on its stderr only; the parent's error then carries its last
    // line, which the fuzz harness counts as a finding (fuzz/fuzz.h).
    if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(nullptr);
    limit_address_space();
    serve();
  }
  ::close(sv[1]);
  ::close(err[1]);
  m_socket = sv[0];
  m_err = err[0];
}

void WorkerProcess::serve() {
  for (;;) {
    char head[9];
    uint64_t n = 0;
    if (!read_all(m_socket, head, sizeof head)) ::_exit(0);
    std::memcpy(&n, head + 1, 8);
    std::string request(size_t(n), '\0');
    if (n && !read_all(m_socket, request.data(), size_t(n))) ::_exit(0);
    try {
      m_handler(*this, head[0], request);
    } catch (const std::exception& e) {
      put('E', e.what());
    } catch (...) {
      put('E', "an unknown exception");
    }
    put('Z', "");
  }
}

void WorkerProcess::put(char type, const std::string& bytes) {
  if (!send_record(m_socket, type, bytes)) ::_exit(3);  // the parent is gone
}

void WorkerProcess::request(char type, const std::string& bytes, double silence_s) {
  m_stderr.clear();
  m_failure.clear();
  m_last_line.clear();
  // (At most 10^9 s, about 32 years: the deadline's clock counts
  // nanoseconds in 64 bits.)
  m_silence_s = silence_s > 0 && std::isfinite(silence_s) ? std::min(silence_s, 1e9) : 0;
  m_hung = false;
  if (m_pid < 0) start();
  if (send_record(m_socket, type, bytes)) return;
  // The worker had died since the last request: a new one.
  reap();
  m_failure.clear();
  m_last_line.clear();
  start();
  if (!send_record(m_socket, type, bytes)) reap();  // next() then reports it
}

void WorkerProcess::drain_stderr() {
  char buf[4096];
  const ssize_t r = ::read(m_err, buf, sizeof buf);
  if (r > 0) {
    m_stderr.append(buf, size_t(r));
    if (m_stderr.size() > 65536) m_stderr.erase(0, m_stderr.size() - 16384);  // keep the last lines
  } else if (r == 0 || (errno != EINTR && errno != EAGAIN)) {
    close_fd(m_err);
  }
}

bool WorkerProcess::read_exact(void* out, size_t n) {
  using Clock = std::chrono::steady_clock;
  auto* p = static_cast<char*>(out);
  // The silence limit runs from the last byte the worker sent (or from the
  // start of this read); its stderr does not count as an answer.
  const auto limit = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(m_silence_s));
  auto deadline = Clock::now() + limit;
  while (n) {
    int wait_ms = -1;
    if (m_silence_s > 0) {
      const auto left = deadline - Clock::now();
      if (left <= Clock::duration::zero()) {
        // Hung: killed here, reaped (and reported) by the caller.
        ::kill(m_pid, SIGKILL);
        m_hung = true;
        return false;
      }
      wait_ms = int(std::min<long long>(std::chrono::ceil<std::chrono::milliseconds>(left).count(), 1 << 30));
    }
    pollfd fds[2] = {{m_socket, POLLIN, 0}, {m_err, POLLIN, 0}};
    const int k = ::poll(fds, m_err >= 0 ? 2 : 1, wait_ms);
    if (k < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    if (k == 0) continue;  // the deadline is checked above
    if (m_err >= 0 && (fds[1].revents & (POLLIN | POLLHUP | POLLERR))) drain_stderr();
    if (!(fds[0].revents & (POLLIN | POLLHUP | POLLERR))) continue;
    const ssize_t r = ::read(m_socket, p, n);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= size_t(r);
    deadline = Clock::now() + limit;
  }
  return true;
}

void WorkerProcess::reap() {
  if (m_pid < 0) return;
  close_fd(m_socket);
  while (m_err >= 0) drain_stderr();  // to its end: the worker has exited or is exiting
  int status = 0;
  while (::waitpid(m_pid, &status, 0) < 0 && errno == EINTR) {
  }
  m_pid = -1;
  if (m_hung) {
    char seconds[32];
    std::snprintf(seconds, sizeof seconds, "%g", m_silence_s);
    m_failure = std::string("did not answer for ") + seconds + " s (killed)";
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    m_failure = "exited";
  } else if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    m_failure = sig == SIGABRT   ? "aborted (SIGABRT)"
                : sig == SIGSEGV ? "crashed (SIGSEGV)"
                : sig == SIGKILL ? "was killed (SIGKILL)"
                                 : "ended by signal " + std::to_string(sig);
  } else {
    m_failure = "exited with status " + std::to_string(WEXITSTATUS(status));
  }
  m_last_line = last_line(m_stderr);
  if (m_last_line.rfind("SUMMARY: ", 0) == 0 && m_last_line.find("Sanitizer: ") != std::string::npos &&
      m_last_line.find("Sanitizer: out-of-memory") == std::string::npos) {
    const std::lock_guard<std::mutex> lock(g_report_mutex);
    g_last_report = m_last_line;
    ++g_sanitizer_reports;
  }
}

size_t WorkerProcess::sanitizer_reports() { return g_sanitizer_reports.load(); }
std::string WorkerProcess::last_sanitizer_report() {
  const std::lock_guard<std::mutex> lock(g_report_mutex);
  return g_last_report;
}

bool WorkerProcess::next(char& type, std::string& bytes) {
  if (m_pid < 0) return false;  // died before the request was sent
  char head[9];
  uint64_t n = 0;
  if (!read_exact(head, sizeof head)) {
    reap();
    return false;
  }
  type = head[0];
  std::memcpy(&n, head + 1, 8);
  bytes.resize(size_t(n));
  if (n && !read_exact(bytes.data(), size_t(n))) {
    reap();
    return false;
  }
  return type != 'Z';
}

}  // namespace optivol
