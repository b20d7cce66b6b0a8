#pragma once
// Helpers shared by the wire tests: the real captures, an independent reader of the PLY the tool writes,
// and a byte-level pcap builder for inputs no real tool would write (other link types, truncation).
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "support/paths.hpp"

namespace ballast::wire::test_support {

inline std::filesystem::path ouster_dir() { return ballast::test::shared_data_dir() / "ouster"; }
inline std::filesystem::path capture(const std::string& stem) { return ouster_dir() / (stem + ".pcap"); }
inline std::filesystem::path metadata(const std::string& stem) { return ouster_dir() / (stem + ".json"); }
inline const char* kLegacy32 = "OS-1-32-G_v2.1.1_1024x10";
inline const char* kRng19128 = "OS-2-128-U1_v2.3.0_1024x10";

inline std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;  // (istreambuf_iterator trips g++ 12's -Wnull-dereference at -O2)
  text << in.rdbuf();
  const std::string s = std::move(text).str();
  return {s.begin(), s.end()};
}
inline void write_bytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

/// A pcap file built byte by byte (pcap 2.4, little-endian, microseconds), independent of libpcap.
class PcapBytes {
 public:
  explicit PcapBytes(std::uint32_t link_type) {
    put32(0xA1B2C3D4);
    put16(2);
    put16(4);
    put32(0);
    put32(0);
    put32(262144);
    put32(link_type);
  }
  void record(std::uint64_t stamp_us, const std::vector<std::uint8_t>& frame) {
    put32(static_cast<std::uint32_t>(stamp_us / 1'000'000));
    put32(static_cast<std::uint32_t>(stamp_us % 1'000'000));
    put32(static_cast<std::uint32_t>(frame.size()));
    put32(static_cast<std::uint32_t>(frame.size()));
    bytes.insert(bytes.end(), frame.begin(), frame.end());
  }
  std::vector<std::uint8_t> bytes;

 private:
  void put16(std::uint16_t v) {
    bytes.push_back(static_cast<std::uint8_t>(v));
    bytes.push_back(static_cast<std::uint8_t>(v >> 8));
  }
  void put32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
};

/// One vertex of the tool's PLY.
struct PlyVertex {
  float x, y, z;
  std::uint32_t range_mm;
  std::uint16_t reflectivity, signal, near_ir, ring, column;
};

/// Reads the binary PLY write_frame_ply writes, checking its header names the expected properties.
inline std::vector<PlyVertex> read_ply(const std::filesystem::path& path, std::string* error) {
  const auto bytes = read_bytes(path);
  const std::string text(bytes.begin(), bytes.end());
  const std::size_t end = text.find("end_header\n");
  if (end == std::string::npos) {
    *error = "no end_header";
    return {};
  }
  const std::string header = text.substr(0, end);
  for (const char* p : {"format binary_little_endian 1.0", "property float x", "property float y", "property float z",
                        "property uint range_mm", "property ushort reflectivity", "property ushort signal",
                        "property ushort near_ir", "property ushort ring", "property ushort column"}) {
    if (header.find(p) == std::string::npos) {
      *error = std::string("header lacks '") + p + "'";
      return {};
    }
  }
  const std::size_t at = header.find("element vertex ");
  const std::size_t n = std::stoul(header.substr(at + 15));
  constexpr std::size_t kStride = 3 * 4 + 4 + 5 * 2;
  const std::size_t body = end + 11;
  if (bytes.size() != body + n * kStride) {
    *error = "body size " + std::to_string(bytes.size() - body) + " for " + std::to_string(n) + " vertices";
    return {};
  }
  std::vector<PlyVertex> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = bytes.data() + body + i * kStride;
    std::memcpy(&out[i].x, p, 4);
    std::memcpy(&out[i].y, p + 4, 4);
    std::memcpy(&out[i].z, p + 8, 4);
    std::memcpy(&out[i].range_mm, p + 12, 4);
    std::memcpy(&out[i].reflectivity, p + 16, 2);
    std::memcpy(&out[i].signal, p + 18, 2);
    std::memcpy(&out[i].near_ir, p + 20, 2);
    std::memcpy(&out[i].ring, p + 22, 2);
    std::memcpy(&out[i].column, p + 24, 2);
  }
  return out;
}

}  // namespace ballast::wire::test_support
