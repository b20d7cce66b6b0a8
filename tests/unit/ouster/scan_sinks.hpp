#pragma once
// A fixed pool of pre-sized scans standing in for the rt Pool + SPSC ring the lead wires in later.
#include <array>
#include <cstddef>

#include "drivers/ouster/scan_assembler.hpp"

namespace ballast::test {

template <std::size_t N>
class FixedScanSink : public drivers::ouster::ScanSink {
 public:
  FixedScanSink(std::uint16_t rings, std::uint16_t columns) {
    for (auto& s : scans_) s.reset(rings, columns);
  }
  LidarScan* acquire_scan() override {
    if (exhausted_) return nullptr;
    LidarScan* s = &scans_[next_ % N];
    ++next_;
    return s;
  }
  void publish_scan(LidarScan& scan) override {
    last_ = &scan;
    ++published_;
  }
  void set_exhausted(bool value) { exhausted_ = value; }
  [[nodiscard]] const LidarScan* last() const { return last_; }
  [[nodiscard]] std::size_t published() const { return published_; }

 private:
  std::array<LidarScan, N> scans_{};
  std::size_t next_ = 0;
  std::size_t published_ = 0;
  const LidarScan* last_ = nullptr;
  bool exhausted_ = false;
};

}  // namespace ballast::test
