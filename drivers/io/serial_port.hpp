#pragma once
// A serial port in raw mode (termios): 8N1, no flow control, no line discipline, non-blocking reads.
// Used for the VN-100 UART and the autopilot's TELEM port; it works the same on a pseudo-terminal,
// which is how the tests and the HIL rig drive it.
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "core/result.hpp"
#include "core/time.hpp"
#include "drivers/io/unique_fd.hpp"

namespace ballast::drivers::io {

/// Baud rates a driver may ask for; termios has a fixed set of speed constants (Bxxx).
bool is_supported_baud(std::uint32_t baud);

class SerialPort {
 public:
  /// Opens `device` (e.g. /dev/ttyS1 or a pty slave) raw at `baud` (9600 … 921600).
  /// Errors name the device, the step and the reason.
  static Result<SerialPort> open(const std::string& device, std::uint32_t baud);
  /// Wraps an already open descriptor (a pty end) and puts it in raw non-blocking mode at `baud`.
  static Result<SerialPort> adopt(UniqueFd fd, const std::string& name, std::uint32_t baud);

  /// Waits up to `timeout_ns` for bytes, then reads what is there (at most out.size()).
  /// Returns the count (0 on timeout), or a negative errno. Never blocks longer than the timeout.
  [[nodiscard]] long read_some(std::span<std::uint8_t> out, TimeNs timeout_ns);
  /// Writes all of `bytes`, waiting up to `timeout_ns` in total for the kernel buffer to drain.
  Status write_all(std::span<const std::uint8_t> bytes, TimeNs timeout_ns);

  [[nodiscard]] int fd() const { return fd_.get(); }
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] std::uint32_t baud() const { return baud_; }

 private:
  SerialPort(UniqueFd fd, std::string name, std::uint32_t baud)
      : fd_(std::move(fd)), name_(std::move(name)), baud_(baud) {}
  UniqueFd fd_;
  std::string name_;
  std::uint32_t baud_ = 0;
};

}  // namespace ballast::drivers::io
