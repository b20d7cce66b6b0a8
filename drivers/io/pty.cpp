#include "drivers/io/pty.hpp"

#include <array>
#include <cerrno>

#include <fcntl.h>
#include <pty.h>
#include <termios.h>

#include "drivers/io/errno_text.hpp"

namespace ballast::drivers::io {

Result<PtyPair> open_pty() {
  int master = -1;
  int slave = -1;
  std::array<char, 128> name{};
  termios raw{};
  ::cfmakeraw(&raw);
  if (::openpty(&master, &slave, name.data(), &raw, nullptr) != 0) return Error{"openpty: " + errno_text(errno)};
  PtyPair pair{UniqueFd(master), UniqueFd(slave), std::string(name.data())};
  for (int fd : {master, slave}) {
    const int flags = ::fcntl(fd, F_GETFL);
    if (flags < 0 || ::fcntl(fd, F_SETFL, flags | O_NONBLOCK | O_CLOEXEC) != 0) {
      return Error{"pty " + pair.slave_name + ": O_NONBLOCK: " + errno_text(errno)};
    }
  }
  return pair;
}

}  // namespace ballast::drivers::io
