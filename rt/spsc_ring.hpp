#pragma once
// SpscRing<T, N>: a bounded single-producer/single-consumer queue for streams between tasks
// (IMU samples, pool handles, telemetry records; DESIGN §3).
//
// Design (after Erik Rigtorp's SPSCQueue and the Linux kernel's kfifo):
//  - the write index and the read index live on separate 64-byte cache lines (the Cortex-A73/A53
//    line size, ARM TRMs), so the producer and the consumer never write the same line;
//  - each side keeps a cached copy of the other side's index on its own line and re-reads the shared
//    one only when the cached copy says full/empty: in steady state a push or pop touches one shared
//    line instead of two;
//  - indices are free-running 64-bit counters (2^64 messages never wrap in practice), so all N slots are
//    usable and any N works: a power of two maps a counter to a slot with a mask, other N with a modulo;
//  - the slots are a std::array inside the object: no allocation, ever. Place a large ring in static
//    storage or allocate it once at start-up.
//
// Guarantees: try_push/try_pop are wait-free (bounded steps), noexcept, and never allocate provided T's
// assignment does not. A value pushed happens-before the pop that returns it (release/acquire), so the
// consumer sees everything the producer wrote before the push — which is what makes passing a
// Pool handle safe. Exactly one thread may push and exactly one (other) thread may pop.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <type_traits>
#include <utility>

namespace ballast::rt {

inline constexpr std::size_t kCacheLineBytes = 64;

template <class T, std::size_t N>
class SpscRing {
  static_assert(N >= 1, "a ring needs at least one slot");
  static_assert(std::is_default_constructible_v<T>, "slots are default-constructed once, up front");
  static_assert(std::is_nothrow_move_assignable_v<T> && std::is_nothrow_copy_assignable_v<T>,
                "push/pop must not throw on the real-time path");

 public:
  SpscRing() = default;
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  static constexpr std::size_t capacity() noexcept { return N; }

  /// Producer only. Copies `value` in; false (and counted in push_failures) if the ring is full.
  bool try_push(const T& value) noexcept {
    return emplace_with([&](T& slot) noexcept { slot = value; });
  }
  /// Producer only. Moves `value` in; false (value untouched) if the ring is full.
  bool try_push(T&& value) noexcept {
    return emplace_with([&](T& slot) noexcept { slot = std::move(value); });
  }

  /// Consumer only. Moves the oldest value into `out`; false if the ring is empty.
  bool try_pop(T& out) noexcept {
    T* slot = front();
    if (slot == nullptr) return false;
    out = std::move(*slot);
    pop();
    return true;
  }
  /// Consumer only. The oldest value, or nullopt if empty.
  std::optional<T> try_pop() noexcept {
    T* slot = front();
    if (slot == nullptr) return std::nullopt;
    std::optional<T> out(std::move(*slot));
    pop();
    return out;
  }
  /// Consumer only. The oldest value in place (no copy), or nullptr if empty; release it with pop().
  T* front() noexcept {
    const std::uint64_t read = read_index_.load(std::memory_order_relaxed);
    if (read == cached_write_index_) {
      cached_write_index_ = write_index_.load(std::memory_order_acquire);
      if (read == cached_write_index_) return nullptr;
    }
    return &slots_[slot_of(read)];
  }
  /// Consumer only, after front() returned a value: frees that slot for the producer.
  void pop() noexcept { read_index_.store(read_index_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }

  /// Any thread. A snapshot: exact when both sides are idle, otherwise within the in-flight operations.
  [[nodiscard]] std::size_t size_approx() const noexcept {
    const std::uint64_t read = read_index_.load(std::memory_order_acquire);
    const std::uint64_t write = write_index_.load(std::memory_order_acquire);
    return write > read ? static_cast<std::size_t>(write - read) : 0;
  }
  [[nodiscard]] bool empty_approx() const noexcept { return size_approx() == 0; }
  /// Any thread. Pushes refused because the ring was full (the producer's drop counter, for telemetry).
  [[nodiscard]] std::uint64_t push_failures() const noexcept { return push_failures_.load(std::memory_order_relaxed); }
  /// Any thread. Values pushed so far.
  [[nodiscard]] std::uint64_t pushed() const noexcept { return write_index_.load(std::memory_order_relaxed); }

 private:
  static constexpr bool kPowerOfTwo = (N & (N - 1)) == 0;
  static constexpr std::size_t slot_of(std::uint64_t index) noexcept {
    if constexpr (kPowerOfTwo) {
      return static_cast<std::size_t>(index & (N - 1));
    } else {
      return static_cast<std::size_t>(index % N);
    }
  }

  template <class Fill>
  bool emplace_with(Fill fill) noexcept {
    const std::uint64_t write = write_index_.load(std::memory_order_relaxed);
    if (write - cached_read_index_ == N) {
      cached_read_index_ = read_index_.load(std::memory_order_acquire);
      if (write - cached_read_index_ == N) {
        push_failures_.store(push_failures_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    fill(slots_[slot_of(write)]);
    write_index_.store(write + 1, std::memory_order_release);
    return true;
  }

  // Producer's line: its index, its cached copy of the consumer's, its drop counter.
  alignas(kCacheLineBytes) std::atomic<std::uint64_t> write_index_{0};
  std::uint64_t cached_read_index_ = 0;
  std::atomic<std::uint64_t> push_failures_{0};
  // Consumer's line.
  alignas(kCacheLineBytes) std::atomic<std::uint64_t> read_index_{0};
  std::uint64_t cached_write_index_ = 0;
  // Slots start on their own line so neither index shares a line with data.
  alignas(kCacheLineBytes) std::array<T, N> slots_{};
};

}  // namespace ballast::rt
