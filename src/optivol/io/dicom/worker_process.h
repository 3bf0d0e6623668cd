// A library's parser run in a worker process (fork), requests and results
// streamed as records over a socket pair: what GDCM does with a malformed
// file (an assertion that aborts, a crash, an allocation past the memory
// limit) ends the worker, not optivol, and the caller says which file did it
// and how (docs/reliability.md, "DICOM through GDCM"). The worker is forked
// once and serves request after request (a fork costs milliseconds in a
// large process; a request tens of microseconds); after it dies the next
// request forks a new one.
//
// The worker runs the handler for each request and nothing else: it must not
// start threads or use the parallel layer (only the forking thread lives in
// it); it leaves with _exit when its parent closes the socket or dies
// (PR_SET_PDEATHSIG). Its stderr is captured: the last line written during a
// request comes back with a failure (GDCM's assertion text), nothing reaches
// the terminal. Its address space is limited to what it had plus the memory
// limit (bulk_allocator.h), so an allocation past that fails in the worker.
// A worker that sends nothing for a request's silence limit is taken as hung
// (a library looping forever): it is killed, and the caller learns that it
// did not answer.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <cstring>
#include <functional>
#include <string>
#include <type_traits>

namespace optivol {

class WorkerProcess {
 public:
  // The handler, in the worker: answers one request with put() records. An
  // exception it throws comes back as a record 'E' holding its message.
  using Handler = std::function<void(WorkerProcess&, char type, const std::string& request)>;
  explicit WorkerProcess(Handler handler) : m_handler(std::move(handler)) {}
  ~WorkerProcess();  // closes the socket (the worker exits) and reaps it
  WorkerProcess(const WorkerProcess&) = delete;
  WorkerProcess& operator=(const WorkerProcess&) = delete;

  // In the parent: sends a request (forking the worker first if none runs).
  // `silence_s` > 0: the longest the worker may go without sending a byte of
  // the answer; past it, next() kills it (SIGKILL) and failure() says "did
  // not answer for N s". 0: no limit.
  void request(char type, const std::string& bytes, double silence_s = 0);
  // In the parent: the next record of the answer; false at its end, or when
  // the worker died (failed() then says so and how).
  bool next(char& type, std::string& bytes);
  bool failed() const { return !m_failure.empty(); }
  bool hung() const { return m_hung; }  // killed for passing the silence limit
  // What ended the worker: "aborted (SIGABRT)", "crashed (SIGSEGV)", "did
  // not answer for 5 s (killed)", ...
  const std::string& failure() const { return m_failure; }
  // The last line it wrote to stderr during the request (GDCM's assertion:
  // "gdcmReader.cxx:479: ...: Assertion `is.good()' failed."), without the
  // program's name.
  const std::string& last_stderr_line() const { return m_last_line; }

  // Workers of this program that ended with a sanitizer's report (sanitized
  // builds; out-of-memory reports aside): the fuzz target counts them as
  // findings (fuzz/fuzz_dicom.cpp). Always 0 in a release build.
  static size_t sanitizer_reports();
  static std::string last_sanitizer_report();  // its SUMMARY line

  // In the worker: sends one record of the answer.
  void put(char type, const std::string& bytes);

 private:
  void start();
  [[noreturn]] void serve();
  bool read_exact(void* out, size_t n);
  void drain_stderr();
  void reap();

  Handler m_handler;
  pid_t m_pid = -1;
  int m_socket = -1;       // the parent's end (the worker's, in the worker)
  int m_err = -1;          // the parent's read end of the worker's stderr
  double m_silence_s = 0;  // the current request's silence limit (0: none)
  bool m_hung = false;     // killed for passing it
  std::string m_stderr, m_failure, m_last_line;
};

// Records' contents: plain values and strings appended and read back in order.
class Pack {
 public:
  template <class T>
  Pack& add(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    m_bytes.append(reinterpret_cast<const char*>(&v), sizeof v);
    return *this;
  }
  Pack& add(const std::string& s) {
    add(uint64_t(s.size()));
    m_bytes += s;
    return *this;
  }
  const std::string& bytes() const { return m_bytes; }

 private:
  std::string m_bytes;
};
class Unpack {
 public:
  explicit Unpack(const std::string& b) : m_bytes(b) {}
  template <class T>
  Unpack& get(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    take(&v, sizeof v);
    return *this;
  }
  Unpack& get(std::string& s) {
    uint64_t n = 0;
    get(n);
    if (n > m_bytes.size() - m_at) n = m_bytes.size() - m_at;
    s.assign(m_bytes, m_at, size_t(n));
    m_at += size_t(n);
    return *this;
  }

 private:
  void take(void* out, size_t n) {
    std::memset(out, 0, n);  // what a short record lacks reads as zeros
    if (n > m_bytes.size() - m_at) n = m_bytes.size() - m_at;
    std::memcpy(out, m_bytes.data() + m_at, n);
    m_at += n;
  }
  const std::string& m_bytes;
  size_t m_at = 0;
};

}  // namespace optivol
