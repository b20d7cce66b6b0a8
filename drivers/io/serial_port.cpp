#include "drivers/io/serial_port.hpp"

#include <cerrno>

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include "drivers/io/errno_text.hpp"

namespace ballast::drivers::io {
namespace {

speed_t speed_constant(std::uint32_t baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 921600:
      return B921600;
    default:
      return B0;
  }
}

int poll_ms(TimeNs timeout_ns) {
  if (timeout_ns <= 0) return 0;
  const TimeNs ms = (timeout_ns + kNsPerMs - 1) / kNsPerMs;
  return ms > 60'000 ? 60'000 : static_cast<int>(ms);
}

}  // namespace

bool is_supported_baud(std::uint32_t baud) { return speed_constant(baud) != B0; }

Result<SerialPort> SerialPort::open(const std::string& device, std::uint32_t baud) {
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return Error{"serial " + device + ": open failed: " + errno_text(errno)};
  return adopt(UniqueFd(fd), device, baud);
}

Result<SerialPort> SerialPort::adopt(UniqueFd fd, const std::string& name, std::uint32_t baud) {
  const speed_t speed = speed_constant(baud);
  if (speed == B0) {
    return Error{"serial " + name + ": unsupported baud rate " + std::to_string(baud) +
                 " (supported: 9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)"};
  }
  termios tio{};
  if (::tcgetattr(fd.get(), &tio) != 0) return Error{"serial " + name + ": tcgetattr: " + errno_text(errno)};
  ::cfmakeraw(&tio);  // no echo, no canonical mode, no signals, 8 data bits
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);  // 8N1, no hardware flow control
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);       // no software flow control
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0) {
    return Error{"serial " + name + ": cfsetspeed " + std::to_string(baud) + ": " + errno_text(errno)};
  }
  if (::tcsetattr(fd.get(), TCSANOW, &tio) != 0) return Error{"serial " + name + ": tcsetattr: " + errno_text(errno)};
  const int flags = ::fcntl(fd.get(), F_GETFL);
  if (flags < 0 || ::fcntl(fd.get(), F_SETFL, flags | O_NONBLOCK) != 0) {
    return Error{"serial " + name + ": O_NONBLOCK: " + errno_text(errno)};
  }
  return SerialPort(std::move(fd), name, baud);
}

long SerialPort::read_some(std::span<std::uint8_t> out, TimeNs timeout_ns) {
  if (out.empty()) return 0;
  pollfd p{fd_.get(), POLLIN, 0};
  const int ready = ::poll(&p, 1, poll_ms(timeout_ns));
  if (ready < 0) return errno == EINTR ? 0 : -errno;
  if (ready == 0) return 0;
  const ssize_t n = ::read(fd_.get(), out.data(), out.size());
  if (n < 0) return (errno == EAGAIN || errno == EINTR) ? 0 : -errno;
  if (n == 0 && (p.revents & (POLLHUP | POLLERR)) != 0) return -EPIPE;
  return static_cast<long>(n);
}

Status SerialPort::write_all(std::span<const std::uint8_t> bytes, TimeNs timeout_ns) {
  std::size_t written = 0;
  TimeNs waited_ns = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd_.get(), bytes.data() + written, bytes.size() - written);
    if (n > 0) {
      written += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EINTR) return Error{"serial " + name_ + ": write: " + errno_text(errno)};
    if (waited_ns >= timeout_ns) {
      return Error{"serial " + name_ + ": write timed out with " + std::to_string(bytes.size() - written) + " of " +
                   std::to_string(bytes.size()) + " bytes unsent"};
    }
    pollfd p{fd_.get(), POLLOUT, 0};
    (void)::poll(&p, 1, 1);
    waited_ns += kNsPerMs;
  }
  return {};
}

}  // namespace ballast::drivers::io
