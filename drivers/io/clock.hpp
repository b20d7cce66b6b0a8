#pragma once
// Host clocks at the I/O boundary. Kernel receive timestamps (SO_TIMESTAMPNS, SO_TIMESTAMPING software)
// are CLOCK_REALTIME; serial reads are stamped with CLOCK_MONOTONIC (immune to clock steps).
#include <ctime>

#include "core/time.hpp"

namespace ballast::drivers::io {

inline TimeNs timespec_to_ns(const timespec& ts) { return static_cast<TimeNs>(ts.tv_sec) * kNsPerS + ts.tv_nsec; }

inline TimeNs realtime_now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return timespec_to_ns(ts);
}

inline TimeNs monotonic_now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return timespec_to_ns(ts);
}

}  // namespace ballast::drivers::io
