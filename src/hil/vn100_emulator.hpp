#pragma once
// A VN-100 on the master end of a pty, for the HIL rig and the loopback tests. It answers the ASCII
// commands the driver sends (binary output register writes and reads, model number), echoing them
// as the sensor does, and writes common-group binary packets at 800 Hz / divisor from measurements the
// simulator supplies. Output starts once a binary output register enables it.
#include <cstdint>
#include <string_view>

#include "core/time.hpp"
#include "drivers/io/serial_port.hpp"
#include "drivers/vn100/vn100_protocol.hpp"

namespace ballast::hil {

class Vn100Emulator final : private drivers::vn100::Vn100Handler {
 public:
  /// `port` is the pty master (or a real UART for a bench test); `baud` is what the sensor is set to.
  explicit Vn100Emulator(drivers::io::SerialPort port) : port_(std::move(port)), parser_(*this) {}

  /// Reads and answers pending commands. Never blocks.
  void service_commands();
  /// Writes one binary packet of `m` if output is enabled and one is due at `now_ns` (800 Hz / divisor).
  /// Returns true when a packet was written.
  bool step(TimeNs now_ns, const drivers::vn100::Vn100Measurement& m);
  /// Writes one packet now with the configured fields (ignores timing). Returns bytes written or 0.
  std::size_t emit(const drivers::vn100::Vn100Measurement& m);
  /// Writes raw bytes (tests inject garbage and corrupt packets this way).
  void write_raw(std::span<const std::uint8_t> bytes);

  /// Makes register writes fail with VNERR `code` (0 = accept), or go unanswered (`silent`).
  void refuse_writes(int code) { refuse_code_ = code; }
  void set_silent(bool silent) { silent_ = silent; }

  [[nodiscard]] const drivers::vn100::BinaryOutputConfig& output() const { return output_; }
  [[nodiscard]] bool output_enabled() const { return enabled_; }
  [[nodiscard]] std::uint64_t commands_answered() const { return answered_; }
  [[nodiscard]] std::uint64_t packets_written() const { return written_; }

 private:
  void on_measurement(const drivers::vn100::Vn100Measurement&, TimeNs) override {}
  void on_ascii(std::string_view body, TimeNs receive_ns) override;
  void reply(std::string_view body);

  drivers::io::SerialPort port_;
  drivers::vn100::Vn100Parser parser_;
  drivers::vn100::BinaryOutputConfig output_{};
  bool enabled_ = false;
  int refuse_code_ = 0;
  bool silent_ = false;
  std::uint64_t answered_ = 0;
  std::uint64_t written_ = 0;
  std::uint64_t bad_checksums_seen_ = 0;
  TimeNs next_due_ns_ = 0;
};

}  // namespace ballast::hil
