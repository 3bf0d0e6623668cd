#include "optivol/util/progress.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>

namespace optivol {

Progress::Progress(size_t total, bool enabled) : m_total(total) {
  if (enabled && ::isatty(STDERR_FILENO)) m_thread = std::thread([this] { run(); });
}

Progress::~Progress() {
  {
    std::lock_guard<std::mutex> lock(m_mutex);
    m_stop = true;
  }
  m_cv.notify_all();
  if (m_thread.joinable()) m_thread.join();
}

void Progress::set(size_t done, const std::string& note) {
  m_done.store(done, std::memory_order_relaxed);
  std::lock_guard<std::mutex> lock(m_mutex);
  m_note = note;
}

void Progress::run() {
  using namespace std::chrono;
  std::unique_lock<std::mutex> lock(m_mutex);
  if (m_cv.wait_for(lock, seconds(1), [this] { return m_stop; })) return;  // finished within a second
  for (;;) {
    const size_t done = m_done.load(std::memory_order_relaxed);
    const int width = 40;
    const int filled = m_total ? int(double(done) / double(m_total) * width) : width;
    std::fprintf(stderr, "\r[%.*s%*s] %3d%% %s", filled, "========================================", width - filled, "",
                 m_total ? int(100.0 * double(done < m_total ? done : m_total) / double(m_total)) : 100,
                 m_note.c_str());
    std::fflush(stderr);
    m_drawn = true;
    if (m_cv.wait_for(lock, milliseconds(200), [this] { return m_stop; })) break;
  }
  if (m_drawn) std::fprintf(stderr, "\r%*s\r", int(48 + m_note.size()), "");
}

}  // namespace optivol
