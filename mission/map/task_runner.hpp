#pragma once
// How mission code uses several cores without owning a thread (DESIGN §2 "Pure mission code"): the caller
// passes a TaskRunner, typically a pool of workers pinned to the big cores that the executive owns. Mission
// code splits its work into `count` independent tasks and calls run(); run() returns after every task has
// finished, which is the only synchronisation mission code relies on.
//
// The call is a plain function pointer and a context pointer, so handing work to the runner never allocates.
#include <cstddef>

namespace ballast::map {

class TaskRunner {
 public:
  using TaskFn = void (*)(void* context, std::size_t task_index);

  virtual ~TaskRunner() = default;
  /// How many tasks may run at the same time (>= 1); mission code sizes its split from it.
  [[nodiscard]] virtual std::size_t concurrency() const = 0;
  /// Calls fn(context, i) once for every i in [0, count), in any order and possibly concurrently, and returns
  /// when all calls have returned. Must not allocate after the runner is set up.
  virtual void run(std::size_t count, TaskFn fn, void* context) = 0;
};

}  // namespace ballast::map
