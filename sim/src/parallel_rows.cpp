#include "parallel_rows.hpp"

#include <pthread.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

namespace twinrig::sim::detail {
namespace {

constexpr int kChunkRows = 8;  // 60 chunks of a 480-row frame: fine enough to balance, few atomics

struct Loop {
  int rows = 0;
  void (*chunk)(void*, int, int) = nullptr;
  void* context = nullptr;
  std::atomic<int> next{0};

  void work() {
    for (int c; (c = next.fetch_add(1, std::memory_order_relaxed)) * kChunkRows < rows;)
      chunk(context, c * kChunkRows, std::min(rows, (c + 1) * kChunkRows));
  }
};

class RowPool {
 public:
  explicit RowPool(int workers) {
    for (int i = 0; i < workers; ++i) threads_.emplace_back([this] { serve(); });
  }
  ~RowPool() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
  }
  RowPool(const RowPool&) = delete;
  RowPool& operator=(const RowPool&) = delete;

  /// False when a loop is already running (the caller then runs its rows itself).
  bool run(Loop& loop) {
    if (busy_.exchange(true, std::memory_order_acquire)) return false;
    {
      std::lock_guard lock(mutex_);
      loop_ = &loop;
      ++generation_;
    }
    wake_.notify_all();
    loop.work();
    {
      // Withdraw the loop so that a worker waking from now on skips it, then wait for those inside.
      std::unique_lock lock(mutex_);
      loop_ = nullptr;
      done_.wait(lock, [this] { return inside_ == 0; });
    }
    busy_.store(false, std::memory_order_release);
    return true;
  }

 private:
  void serve() {
    std::uint64_t seen = 0;
    std::unique_lock lock(mutex_);
    for (;;) {
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      Loop* loop = loop_;
      if (!loop) continue;
      ++inside_;
      lock.unlock();
      loop->work();
      lock.lock();
      if (--inside_ == 0) done_.notify_one();
    }
  }

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::uint64_t generation_ = 0;
  Loop* loop_ = nullptr;
  int inside_ = 0;
  bool stop_ = false;
  std::atomic<bool> busy_{false};
};

int pool_workers() {
  return std::clamp(static_cast<int>(std::thread::hardware_concurrency()), 1, 8) - 1;
}

// The pool of this process. A forked child has none of its parent's threads: it starts its own
// (the parent's pool object is abandoned in the child, never joined).
RowPool* g_pool = nullptr;
std::once_flag g_atfork;

RowPool& pool() {
  std::call_once(g_atfork, [] { pthread_atfork(nullptr, nullptr, [] { g_pool = nullptr; }); });
  static std::mutex create;
  std::lock_guard lock(create);
  if (!g_pool) g_pool = new RowPool(pool_workers());  // lives to the process's end: workers may run at exit
  return *g_pool;
}

}  // namespace

void run_row_chunks(int rows, void (*chunk)(void*, int, int), void* context) {
  static const int workers = pool_workers();
  if (workers == 0 || rows < 2 * kChunkRows) {
    chunk(context, 0, rows);
    return;
  }
  Loop loop;
  loop.rows = rows;
  loop.chunk = chunk;
  loop.context = context;
  if (!pool().run(loop)) loop.work();
}

}  // namespace twinrig::sim::detail
