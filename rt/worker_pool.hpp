#pragma once
// A pool of persistent workers for data-parallel work inside one task (DESIGN §2): `threads` − 1 workers plus
// the calling thread. run() hands out task indices through an atomic counter and waits for all of them; it
// does not allocate. Mission code sees it through map::TaskRunner (mission/map/task_runner.hpp), adapted by
// the caller, so rt/ stays free of mission types. Pinning the workers is the caller's business (the
// executive's core classes).
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <thread>
#include <vector>

namespace ballast::rt {

class WorkerPool {
 public:
  explicit WorkerPool(std::size_t threads) : threads_(threads == 0 ? 1 : threads) {
    for (std::size_t i = 1; i < threads_; ++i) workers_.emplace_back([this] { worker(); });
  }
  ~WorkerPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  [[nodiscard]] std::size_t concurrency() const { return threads_; }

  using TaskFn = void (*)(void* context, std::size_t task_index);

  /// Calls fn(context, i) for every i in [0, count) on the workers and the calling thread; returns when all
  /// have returned. Never allocates.
  void run(std::size_t count, TaskFn fn, void* context) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      fn_ = fn;
      context_ = context;
      count_ = count;
      next_.store(0);
      done_ = 0;
      finished_workers_ = 0;
      ++generation_;
    }
    wake_.notify_all();
    const std::size_t mine = drain();
    std::unique_lock<std::mutex> lock(mutex_);
    done_ += mine;
    // Every worker has left drain() for this generation, so the next run() may reset the job safely.
    finished_.wait(lock, [&] { return done_ == count_ && finished_workers_ == workers_.size(); });
  }

 private:
  std::size_t drain() {
    std::size_t n = 0;
    for (std::size_t i = next_.fetch_add(1); i < count_; i = next_.fetch_add(1)) {
      fn_(context_, i);
      ++n;
    }
    return n;
  }
  void worker() {
    std::size_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
      }
      const std::size_t mine = drain();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        done_ += mine;
        ++finished_workers_;
      }
      finished_.notify_all();
    }
  }

  std::size_t threads_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable finished_;
  TaskFn fn_ = nullptr;
  void* context_ = nullptr;
  std::size_t count_ = 0;
  std::atomic<std::size_t> next_{0};
  std::size_t done_ = 0;
  std::size_t finished_workers_ = 0;
  std::size_t generation_ = 0;
  bool stop_ = false;
};

}  // namespace ballast::rt
