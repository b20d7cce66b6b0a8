#pragma once
// errno as text for error messages at the I/O boundary ("bind 127.0.0.1:7502: Address already in use").
#include <cstring>
#include <string>

namespace ballast::drivers::io {

inline std::string errno_text(int err) { return std::string(std::strerror(err)); }

}  // namespace ballast::drivers::io
