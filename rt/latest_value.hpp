#pragma once
// LatestValue<T>: a single-writer, many-reader slot for state (pose, setpoint, battery, mode): readers
// want the newest value, not every value (DESIGN §3).
//
// A sequence lock. The writer bumps the sequence to odd, writes, bumps it to even; a reader copies the
// value between two reads of the sequence and retries if the sequence was odd or changed. The writer
// never waits for readers (a reader cannot block it), and never allocates.
//
// The value is stored as atomic 64-bit words, not as a plain T: a plain racy copy would be a data race
// (undefined behaviour, and ThreadSanitizer rightly reports it). The words are written with release and
// read with acquire, so a reader that sees any word of a new value also sees the odd sequence that
// announced it — the fence-free variant in H.-J. Boehm, "Can seqlocks get along with programming language
// memory models?" (MSPC 2012). No standalone fences, so ThreadSanitizer checks exactly this code; on x86
// these are plain moves, on ARMv8 stlr/ldar. T must be trivially copyable (numbers, fixed arrays, enums).
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace ballast::rt {

template <class T>
class LatestValue {
  static_assert(std::is_trivially_copyable_v<T>, "LatestValue copies T word by word");
  static_assert(std::is_default_constructible_v<T>);

 public:
  LatestValue() noexcept { store_words(T{}); }
  explicit LatestValue(const T& initial) noexcept { store_words(initial); }
  LatestValue(const LatestValue&) = delete;
  LatestValue& operator=(const LatestValue&) = delete;

  /// Writer only (one thread). Wait-free: O(sizeof(T)) stores, whatever readers do.
  void publish(const T& value) noexcept {
    const std::uint64_t seq = sequence_.load(std::memory_order_relaxed);
    sequence_.store(seq + 1, std::memory_order_relaxed);
    store_words(value);
    sequence_.store(seq + 2, std::memory_order_release);
  }

  /// Any thread. One attempt: true and `out` set to a consistent value if no write overlapped, false
  /// (out unspecified) if the writer was mid-write.
  bool try_read(T& out) const noexcept {
    std::uint64_t version = 0;
    return try_read_versioned(out, version);
  }

  /// Any thread. Retries until it gets a consistent copy; returns the version of that copy: 0 before
  /// the first publish, then 1, 2, ... (one per publish) — compare versions to detect a fresh value.
  /// Lock-free: it can only be made to retry by a writer that is making progress.
  std::uint64_t read(T& out) const noexcept {
    std::uint64_t version = 0;
    while (!try_read_versioned(out, version)) {
    }
    return version;
  }

  /// Any thread. Number of publishes so far.
  [[nodiscard]] std::uint64_t version() const noexcept { return sequence_.load(std::memory_order_acquire) / 2; }

 private:
  static constexpr std::size_t kWords = (sizeof(T) + sizeof(std::uint64_t) - 1) / sizeof(std::uint64_t);

  bool try_read_versioned(T& out, std::uint64_t& version) const noexcept {
    const std::uint64_t before = sequence_.load(std::memory_order_acquire);
    if ((before & 1U) != 0) return false;
    std::array<std::uint64_t, kWords> copy{};
    for (std::size_t i = 0; i < kWords; ++i) copy[i] = words_[i].load(std::memory_order_acquire);
    if (sequence_.load(std::memory_order_relaxed) != before) return false;
    std::memcpy(static_cast<void*>(&out), copy.data(), sizeof(T));
    version = before / 2;
    return true;
  }

  void store_words(const T& value) noexcept {
    std::array<std::uint64_t, kWords> copy{};
    std::memcpy(copy.data(), &value, sizeof(T));
    for (std::size_t i = 0; i < kWords; ++i) words_[i].store(copy[i], std::memory_order_release);
  }

  alignas(64) std::atomic<std::uint64_t> sequence_{0};
  std::array<std::atomic<std::uint64_t>, kWords> words_{};
};

}  // namespace ballast::rt
