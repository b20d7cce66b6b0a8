#pragma once
// Time in Ballast is a signed 64-bit count of nanoseconds (DESIGN §2 "Frames and units").
// 2^63 ns is about 292 years, so a mission clock never overflows; differences are exact.
#include <cmath>
#include <cstdint>

namespace ballast {

using TimeNs = std::int64_t;  ///< a point in time or a duration, in nanoseconds

inline constexpr TimeNs kNsPerUs = 1'000;
inline constexpr TimeNs kNsPerMs = 1'000'000;
inline constexpr TimeNs kNsPerS = 1'000'000'000;

/// Seconds (floating) to nanoseconds, rounded to the nearest nanosecond.
constexpr TimeNs seconds_to_ns(double seconds) {
  return static_cast<TimeNs>(seconds * 1e9 + (seconds >= 0.0 ? 0.5 : -0.5));
}

/// Nanoseconds to seconds (floating).
constexpr double ns_to_seconds(TimeNs ns) { return static_cast<double>(ns) * 1e-9; }

/// The period of a rate in hertz, in nanoseconds; 0 for a non-positive rate.
constexpr TimeNs period_ns_from_hz(double rate_hz) { return rate_hz > 0.0 ? seconds_to_ns(1.0 / rate_hz) : 0; }

}  // namespace ballast
