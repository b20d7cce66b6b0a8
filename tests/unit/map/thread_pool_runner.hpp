#pragma once
// The map's TaskRunner over rt::WorkerPool, for tests and benchmarks.
#include <cstddef>

#include "mission/map/task_runner.hpp"
#include "rt/worker_pool.hpp"

namespace ballast::test {

class ThreadPoolRunner final : public ballast::map::TaskRunner {
 public:
  explicit ThreadPoolRunner(std::size_t threads) : pool_(threads) {}
  [[nodiscard]] std::size_t concurrency() const override { return pool_.concurrency(); }
  void run(std::size_t count, TaskFn fn, void* context) override { pool_.run(count, fn, context); }

 private:
  rt::WorkerPool pool_;
};

}  // namespace ballast::test
