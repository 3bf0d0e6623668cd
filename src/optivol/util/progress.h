// A terminal progress bar that appears only for work lasting over a second.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <string>
#include <thread>

namespace optivol {

class Progress {
 public:
  Progress(size_t total, bool enabled);
  ~Progress();
  void add(size_t n) { m_done.fetch_add(n, std::memory_order_relaxed); }
  // Sets the work done (of total) and a note shown after the bar, such as a
  // film's samples per pixel and current error.
  void set(size_t done, const std::string& note);

 private:
  void run();
  size_t m_total;
  std::atomic<size_t> m_done{0};
  bool m_stop = false;
  bool m_drawn = false;
  std::string m_note;  // guarded by m_mutex
  std::mutex m_mutex;
  std::condition_variable m_cv;
  std::thread m_thread;
};

}  // namespace optivol
