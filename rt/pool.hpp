#pragma once
// Pool<T, N>: N pre-allocated large buffers (LiDAR scans, images) that tasks pass to each other by
// handle through an SpscRing, so a 64×1024 scan moves between the driver and mapping without a copy and
// without the heap (DESIGN §3).
//
// Ownership protocol: acquire() gives the caller exclusive use of one slot; it fills the slot, pushes
// the handle through a ring (the ring's release/acquire makes the contents visible to the consumer), the
// consumer reads the slot and release()s the handle, from its own thread. Exhaustion is a counted,
// normal outcome (the producer drops that scan), never a crash; releasing a handle that is not held
// (double release, a forged index) is refused and counted.
//
// The free list is a lock-free stack of slot indices whose head carries a 32-bit tag against ABA, so
// acquire and release may run on any threads (typically one producer and one consumer). Both are
// lock-free, noexcept and allocation-free.
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>

namespace ballast::rt {

/// A slot of a Pool, small enough to pass through rings by value.
struct PoolHandle {
  static constexpr std::uint32_t kInvalid = 0xFFFF'FFFFU;
  std::uint32_t index = kInvalid;
  [[nodiscard]] bool valid() const noexcept { return index != kInvalid; }
  friend bool operator==(PoolHandle, PoolHandle) = default;
};

template <class T, std::size_t N>
class Pool {
  static_assert(N >= 1 && N < PoolHandle::kInvalid, "pool size out of range");

 public:
  Pool() noexcept {
    for (std::size_t i = 0; i < N; ++i) {
      next_[i].store(i + 1 < N ? static_cast<std::uint32_t>(i + 1) : PoolHandle::kInvalid, std::memory_order_relaxed);
      held_[i].store(false, std::memory_order_relaxed);
    }
    head_.store(pack(0, 0), std::memory_order_release);
  }
  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;

  static constexpr std::size_t capacity() noexcept { return N; }

  /// Start-up only (before any acquire): size every buffer, e.g. `pool.prepare_each([](LidarScan& s) {
  /// s.reset(64, 1024); })`. This is where the pool's memory is actually allocated.
  template <class Prepare>
  void prepare_each(Prepare prepare) {
    for (T& slot : slots_) prepare(slot);
  }

  /// Any thread. A free slot for exclusive use, or nullopt (counted in exhausted_count) if all N are held.
  std::optional<PoolHandle> acquire() noexcept {
    std::uint64_t head = head_.load(std::memory_order_acquire);
    for (;;) {
      const std::uint32_t index = index_of(head);
      if (index == PoolHandle::kInvalid) {
        exhausted_.fetch_add(1, std::memory_order_relaxed);
        return std::nullopt;
      }
      // next_[index] may be rewritten by a racing release; the tag in head makes the CAS fail then.
      const std::uint32_t next = next_[index].load(std::memory_order_relaxed);
      if (head_.compare_exchange_weak(head, pack(next, tag_of(head) + 1), std::memory_order_acq_rel,
                                      std::memory_order_acquire)) {
        held_[index].store(true, std::memory_order_relaxed);
        in_use_.fetch_add(1, std::memory_order_relaxed);
        return PoolHandle{index};
      }
    }
  }

  /// Any thread, by the holder. Returns the slot to the pool. False (and counted in bad_releases) for a
  /// handle that is invalid, out of range or not currently held; the pool is unchanged then.
  bool release(PoolHandle handle) noexcept {
    if (handle.index >= N) {
      bad_releases_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    bool expected = true;
    if (!held_[handle.index].compare_exchange_strong(expected, false, std::memory_order_relaxed)) {
      bad_releases_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    in_use_.fetch_sub(1, std::memory_order_relaxed);
    std::uint64_t head = head_.load(std::memory_order_relaxed);
    for (;;) {
      next_[handle.index].store(index_of(head), std::memory_order_relaxed);
      // release: the holder's reads/writes of the slot happen-before the next acquirer's.
      if (head_.compare_exchange_weak(head, pack(handle.index, tag_of(head) + 1), std::memory_order_release,
                                      std::memory_order_relaxed)) {
        return true;
      }
    }
  }

  /// The buffer of a held handle. Precondition: handle came from acquire() and is still held.
  T& operator[](PoolHandle handle) noexcept { return slots_[handle.index]; }
  const T& operator[](PoolHandle handle) const noexcept { return slots_[handle.index]; }

  /// Any thread. Slots currently held.
  [[nodiscard]] std::size_t in_use() const noexcept { return in_use_.load(std::memory_order_relaxed); }
  /// Any thread. acquire() calls that found the pool empty.
  [[nodiscard]] std::uint64_t exhausted_count() const noexcept { return exhausted_.load(std::memory_order_relaxed); }
  /// Any thread. release() calls refused (not held, invalid).
  [[nodiscard]] std::uint64_t bad_releases() const noexcept { return bad_releases_.load(std::memory_order_relaxed); }

 private:
  static constexpr std::uint64_t pack(std::uint32_t index, std::uint64_t tag) noexcept { return (tag << 32U) | index; }
  static constexpr std::uint32_t index_of(std::uint64_t head) noexcept {
    return static_cast<std::uint32_t>(head & 0xFFFF'FFFFU);
  }
  static constexpr std::uint64_t tag_of(std::uint64_t head) noexcept { return (head >> 32U) & 0xFFFF'FFFFU; }

  alignas(64) std::atomic<std::uint64_t> head_{0};
  std::atomic<std::size_t> in_use_{0};
  std::atomic<std::uint64_t> exhausted_{0};
  std::atomic<std::uint64_t> bad_releases_{0};
  std::array<std::atomic<std::uint32_t>, N> next_{};
  std::array<std::atomic<bool>, N> held_{};
  std::array<T, N> slots_{};
};

}  // namespace ballast::rt
