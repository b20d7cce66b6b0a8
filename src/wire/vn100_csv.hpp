#pragma once
// VN-100 byte streams (what crossed the serial port, e.g. recorded with `cat /dev/ttyUSB0 > imu.bin`) as CSV:
// one row per binary packet the driver's parser accepts (drivers/vn100/vn100_protocol.hpp), a fixed set of
// columns with the sensor's own units and body frame (FRD); a field the packet does not carry is an empty
// cell. ASCII responses are counted, bad packets counted (bad CRC, unsupported group, bad header).
#include <cstdint>
#include <ostream>
#include <span>

#include "drivers/vn100/vn100_protocol.hpp"

namespace ballast::wire {

/// The header row.
const char* vn100_csv_header();

/// Decodes the whole stream, writes the header and one row per packet. Returns the parser's counters.
drivers::vn100::Vn100ParserStats write_vn100_csv(std::span<const std::uint8_t> bytes, std::ostream& csv);

}  // namespace ballast::wire
