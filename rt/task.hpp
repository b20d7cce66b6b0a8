#pragma once
// What the executive runs: a task is any object with `void run(TimeNs now)` (or a callable taking
// TimeNs), referenced — not owned — by a TaskRef, and described by one row of the task table.
//
//   rt::TaskSpec table[] = {
//     // name        task      rate               core class          prio  budget_us
//     {"imu",        imu,      rt::Rate::hz(400), rt::CoreClass::little, 90,  200},
//     {"guidance",   guidance, rt::Rate::hz(100), rt::CoreClass::big,    80,  2'000},
//     {"mapping",    mapping,  rt::Rate::hz(10),  rt::CoreClass::big,    60,  60'000},
//     {"planning",   planner,  rt::Rate::hz(1),   rt::CoreClass::big,    40,  400'000, /*max_periods=*/3},
//   };
//
// `now` is the scheduled release time of the cycle (epoch + n · period), identical in real-time and
// lockstep mode, so a task's outputs depend only on its inputs and `now`, never on wake-up jitter.
#include <concepts>
#include <cstdint>
#include <memory>
#include <string_view>
#include <type_traits>

#include "rt/clock.hpp"

namespace ballast::rt {

/// Optional base for task objects; any type with a matching run() works without it.
class Task {
 public:
  virtual ~Task() = default;
  virtual void run(TimeNs now) = 0;
};

class TaskRef;

template <class T>
concept HasRun = requires(T& object, TimeNs now) {
  object.run(now);
};

template <class T>
concept TaskLike = (HasRun<T> || std::invocable<T&, TimeNs>)&&!std::same_as<std::remove_cv_t<T>, TaskRef>;

/// A non-owning, allocation-free reference to a task object or callable (two pointers). The referenced
/// object must outlive every Executive that uses the table.
class TaskRef {
 public:
  template <TaskLike T>
  TaskRef(T& object) noexcept  // NOLINT(google-explicit-constructor): table rows read `{"imu", imu, ...}`
      : object_(const_cast<void*>(static_cast<const void*>(std::addressof(object)))), call_(&call<T>) {}
  /// A temporary would dangle: keep the task (or lambda) in a named variable.
  template <class T>
  requires(!std::is_lvalue_reference_v<T> && !std::same_as<std::remove_cv_t<T>, TaskRef>) TaskRef(T&& temporary)
  = delete;

  void run(TimeNs now) const { call_(object_, now); }

 private:
  template <class T>
  static void call(void* object, TimeNs now) {
    if constexpr (HasRun<T>) {
      static_cast<T*>(object)->run(now);
    } else {
      (*static_cast<T*>(object))(now);
    }
  }
  void* object_;
  void (*call_)(void*, TimeNs);
};

/// A task's rate: a frequency that must divide the base tick exactly, or a divisor of the base tick.
struct Rate {
  double rate_hz = 0.0;       ///< used when divisor == 0
  std::uint32_t divisor = 0;  ///< run every `divisor` base ticks
  static constexpr Rate hz(double frequency_hz) noexcept { return Rate{frequency_hz, 0}; }
  static constexpr Rate every_ticks(std::uint32_t base_ticks) noexcept { return Rate{0.0, base_ticks}; }
};

/// The core class a task's rate group is pinned to (DESIGN §3: big = Cortex-A73, little = Cortex-A53).
enum class CoreClass : std::uint8_t { any, big, little };

[[nodiscard]] constexpr std::string_view to_string(CoreClass core_class) noexcept {
  switch (core_class) {
    case CoreClass::big:
      return "big";
    case CoreClass::little:
      return "little";
    case CoreClass::any:
      break;
  }
  return "any";
}

/// One row of the task table. Rows with the same (period, core class, priority) form one rate group —
/// one thread — and run in table order within it. A row with max_periods > 1 always gets a group of
/// its own, so its long runs delay nobody else.
struct TaskSpec {
  std::string_view name;  ///< unique; appears in statistics and errors
  TaskRef task;
  Rate rate;
  CoreClass core_class = CoreClass::any;
  int priority = 1;            ///< SCHED_FIFO 1..99, higher preempts lower
  std::int64_t budget_us = 0;  ///< a run longer than this is an overrun; must be > 0
  /// A run may last up to this many periods of its group before the cycle counts as a slip (planning at
  /// 1–2 Hz "may take several periods"); the releases it covers are skipped, counted, not slips.
  std::uint32_t max_periods = 1;
};

}  // namespace ballast::rt
