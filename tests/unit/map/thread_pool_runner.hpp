#pragma once
// A minimal TaskRunner for tests and benchmarks: `threads` − 1 persistent workers plus the calling thread.
// run() hands out task indices through an atomic counter and waits for all of them; it does not allocate.
// (The flight program's runner lives with the executive in rt/; this one only exercises the mission code.)
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <thread>
#include <vector>

#include "mission/map/task_runner.hpp"

namespace ballast::test {

class ThreadPoolRunner final : public ballast::map::TaskRunner {
 public:
  explicit ThreadPoolRunner(std::size_t threads) : threads_(threads == 0 ? 1 : threads) {
    for (std::size_t i = 1; i < threads_; ++i) workers_.emplace_back([this] { worker(); });
  }
  ~ThreadPoolRunner() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }
  ThreadPoolRunner(const ThreadPoolRunner&) = delete;
  ThreadPoolRunner& operator=(const ThreadPoolRunner&) = delete;

  [[nodiscard]] std::size_t concurrency() const override { return threads_; }

  void run(std::size_t count, TaskFn fn, void* context) override {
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

}  // namespace ballast::test
