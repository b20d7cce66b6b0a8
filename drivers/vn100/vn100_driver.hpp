#pragma once
// The VN-100 IMU task's I/O: a raw serial port, the stream parser, and an output sink for ImuSample
// (the lead connects it to the rt SPSC ring to guidance). poll() is one bounded step: wait up to a
// timeout, read what is there, parse, push samples. configure() writes a binary output register and
// waits for the sensor's echo (or its VNERR) before returning. No allocation after open().
#include <cstdint>
#include <memory>
#include <string>

#include "core/imu_sample.hpp"
#include "core/result.hpp"
#include "drivers/io/serial_port.hpp"
#include "drivers/vn100/vn100_protocol.hpp"

namespace ballast::drivers::vn100 {

/// Receives IMU samples. Must not block (a ring push that drops on full is the intended use).
class ImuSampleSink {
 public:
  virtual ~ImuSampleSink() = default;
  virtual void push_imu(const ImuSample& sample) = 0;
};

struct Vn100DriverStats {
  std::uint64_t bytes = 0;
  std::uint64_t samples = 0;              ///< pushed to the sink
  std::uint64_t packets_without_imu = 0;  ///< good packets with neither gyro nor accel fields
  std::uint64_t read_errors = 0;
  std::uint64_t sensor_errors = 0;  ///< VNERR lines received
  int last_sensor_error = 0;
};

class Vn100Driver final : private Vn100Handler {
 public:
  /// Opens `device` at `baud` (up to 921600).
  static Result<std::unique_ptr<Vn100Driver>> open(const std::string& device, std::uint32_t baud, ImuSampleSink& sink);
  /// Runs over an already open port (a pty in tests and HIL).
  static std::unique_ptr<Vn100Driver> over(io::SerialPort port, ImuSampleSink& sink);

  /// Writes the binary output register for `config` and waits up to `timeout_ns` per attempt for the
  /// echo, retrying `attempts` times. Binary packets arriving meanwhile are still delivered.
  /// Errors say which register, what the sensor answered (VNERR code and meaning) or that it was silent.
  Status configure(const BinaryOutputConfig& config, TimeNs timeout_ns = 200 * kNsPerMs, int attempts = 3);

  /// One step: waits up to `timeout_ns`, reads and parses. Returns the number of samples pushed.
  std::size_t poll(TimeNs timeout_ns);

  [[nodiscard]] const Vn100ParserStats& parser_stats() const { return parser_.stats(); }
  [[nodiscard]] const Vn100DriverStats& stats() const { return stats_; }
  [[nodiscard]] io::SerialPort& port() { return port_; }

 private:
  Vn100Driver(io::SerialPort port, ImuSampleSink& sink) : port_(std::move(port)), sink_(&sink), parser_(*this) {}
  void on_measurement(const Vn100Measurement& m, TimeNs receive_ns) override;
  void on_ascii(std::string_view body, TimeNs receive_ns) override;

  io::SerialPort port_;
  ImuSampleSink* sink_;
  Vn100Parser parser_;
  Vn100DriverStats stats_;
  std::array<std::uint8_t, 1024> read_buf_{};
  std::size_t pushed_this_poll_ = 0;
  // The response the configure() loop is waiting for.
  bool awaiting_ = false;
  bool answered_ = false;
  AsciiResponse answer_;
  BinaryOutputConfig expected_;
};

}  // namespace ballast::drivers::vn100
