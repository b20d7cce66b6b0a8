// VN-100 byte streams to CSV through the driver's parser: rows for good packets, bad ones counted.
#include "wire/vn100_csv.hpp"

#include <sstream>

#include <gtest/gtest.h>

#include "drivers/vn100/vn100_protocol.hpp"

namespace ballast::wire {
namespace {

namespace vn = drivers::vn100;

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::vector<std::string> cells(const std::string& row) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(row);
  while (std::getline(in, cell, ',')) out.push_back(cell);
  if (!row.empty() && row.back() == ',') out.emplace_back();
  return out;
}

TEST(Vn100Csv, OneRowPerGoodPacketAndBadCrcCounted) {
  std::vector<std::uint8_t> stream{0x12, 0x34};  // a partial packet from before the recording started
  std::array<std::uint8_t, 256> p{};
  const std::uint16_t mask = vn::kTimeStartup | vn::kQuaternion | vn::kAngularRate | vn::kAccel;
  std::vector<std::size_t> starts;
  for (int i = 0; i < 5; ++i) {
    vn::Vn100Measurement m;
    m.time_startup_ns = 1'000'000ULL * static_cast<std::uint64_t>(i + 1);
    m.accel_frd_mps2 = Eigen::Vector3f(0.5F, -0.25F, -9.75F);
    m.angular_rate_frd_radps = Eigen::Vector3f(0.0F, 0.125F, static_cast<float>(i));
    const std::size_t n = vn::write_common_packet(m, mask, p);
    ASSERT_GT(n, 0U);
    starts.push_back(stream.size());
    stream.insert(stream.end(), p.begin(), p.begin() + static_cast<std::ptrdiff_t>(n));
  }
  stream[starts[2] + 10] ^= 0x01;  // packet 2 corrupted
  std::ostringstream csv;
  const auto stats = write_vn100_csv(stream, csv);
  EXPECT_EQ(stats.packets, 4U);
  EXPECT_EQ(stats.bad_crc, 1U);
  const auto rows = lines(csv.str());
  ASSERT_EQ(rows.size(), 5U);
  const auto header = cells(rows[0]);
  EXPECT_EQ(header.size(), 35U);
  EXPECT_EQ(header[2], "time_startup_ns");
  for (std::size_t r = 1; r < rows.size(); ++r) {
    const auto c = cells(rows[r]);
    ASSERT_EQ(c.size(), header.size()) << rows[r];
    EXPECT_EQ(c[1], "0x0131");
    EXPECT_EQ(c[3], "") << "no YawPitchRoll in this packet";
    EXPECT_EQ(c[13], "0.5");
    EXPECT_EQ(c[15], "-9.75");
    EXPECT_EQ(c[11], "0.125");
  }
  EXPECT_EQ(cells(rows[2])[2], "2000000");
  EXPECT_EQ(cells(rows[3])[2], "4000000") << "packet 2 (time 3 ms) was the corrupted one";
}

}  // namespace
}  // namespace ballast::wire
