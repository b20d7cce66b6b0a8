#pragma once
// A pseudo-terminal pair (openpty): the HIL rig and the tests put a device emulator on the master end
// and the unmodified driver on the slave end, so the driver's termios/serial path is exercised.
#include <string>

#include "core/result.hpp"
#include "drivers/io/unique_fd.hpp"

namespace ballast::drivers::io {

struct PtyPair {
  UniqueFd master;
  UniqueFd slave;
  std::string slave_name;  ///< /dev/pts/N: what a driver would be configured with
};

/// Opens a pty pair with the slave in raw mode.
Result<PtyPair> open_pty();

}  // namespace ballast::drivers::io
