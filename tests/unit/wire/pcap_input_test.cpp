// The capture layer (libpcap reading, Ethernet/IPv4/UDP, fragment reassembly) and bad input: a truncated
// pcap, a pcap of another link type, a file that is no pcap, metadata missing a key, a non-Ouster UDP
// stream on the lidar port, other traffic in the capture. Each gives a clear message or a count; none crashes.
#include <algorithm>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "drivers/ouster/ouster_metadata.hpp"
#include "support/paths.hpp"
#include "unit/ouster/pcap_records.hpp"
#include "wire/ouster_capture.hpp"
#include "wire/pcap_file.hpp"
#include "wire/udp_frames.hpp"
#include "wire_test_support.hpp"

namespace ballast::wire {
namespace {

namespace ouster = drivers::ouster;
using namespace test_support;

ouster::SensorInfo sensor(const char* stem) {
  auto info = ouster::load_metadata(metadata(stem));
  EXPECT_TRUE(info.ok());
  return info.ok() ? info.value() : ouster::SensorInfo{};
}

std::vector<LidarScan> frames_of(const std::filesystem::path& pcap, const ouster::SensorInfo& info,
                                 OusterCaptureSummary* summary = nullptr) {
  std::vector<LidarScan> frames;
  OusterCaptureHandlers h;
  h.on_frame = [&](const LidarScan& s) { frames.push_back(s); };
  auto result = decode_ouster_pcap(pcap, info, {}, h);
  EXPECT_TRUE(result.ok()) << (result.ok() ? "" : result.error().message);
  if (result.ok() && summary != nullptr) *summary = result.value();
  return frames;
}

void expect_same_frame(const LidarScan& a, const LidarScan& b) {
  EXPECT_EQ(a.frame_id, b.frame_id);
  EXPECT_EQ(a.stamp_ns, b.stamp_ns);
  EXPECT_EQ(a.missing_columns, b.missing_columns);
  EXPECT_EQ(a.range_mm, b.range_mm);
  EXPECT_EQ(a.reflectivity, b.reflectivity);
  EXPECT_EQ(a.signal, b.signal);
  EXPECT_EQ(a.near_ir, b.near_ir);
  EXPECT_EQ(a.column_stamp_ns, b.column_stamp_ns);
}

TEST(PcapReader, ReadsTheRealCaptureRecordByRecord) {
  auto reader = PcapReader::open(capture(kRng19128));
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  EXPECT_EQ(reader->link_type(), LinkType::kEthernet);
  PcapRecord r;
  std::size_t n = 0;
  TimeNs first = 0;
  while (reader->next(r) == PcapReader::Next::kRecord) {
    if (n++ == 0) first = r.stamp_ns;
    EXPECT_EQ(r.bytes.size(), r.original_bytes);
  }
  EXPECT_EQ(n, 74U);
  EXPECT_EQ(first, 1'650'411'847'014'372'000LL) << "2022-04-19, microseconds scaled to ns";
}

TEST(PcapReader, RefusesACaptureOfAnotherLinkType) {
  PcapBytes file(105);  // LINKTYPE_IEEE802_11: Wi-Fi frames
  file.record(0, std::vector<std::uint8_t>(40, 0));
  ballast::test::TempDir dir("wire-pcap");
  write_bytes(dir.path() / "wifi.pcap", file.bytes);
  auto reader = PcapReader::open(dir.path() / "wifi.pcap");
  ASSERT_FALSE(reader.ok());
  EXPECT_NE(reader.error().message.find("wifi.pcap"), std::string::npos) << reader.error().message;
  EXPECT_NE(reader.error().message.find("link type 105 (IEEE802_11"), std::string::npos) << reader.error().message;
  EXPECT_NE(reader.error().message.find("not supported"), std::string::npos) << reader.error().message;
}

TEST(PcapReader, RefusesAFileThatIsNoPcap) {
  ballast::test::TempDir dir("wire-pcap");
  const auto path = dir.write("notes.pcap", "this is a text file, not a capture\n");
  auto reader = PcapReader::open(path);
  ASSERT_FALSE(reader.ok());
  EXPECT_NE(reader.error().message.find("notes.pcap: not a readable pcap capture"), std::string::npos)
      << reader.error().message;
  EXPECT_FALSE(PcapReader::open(dir.path() / "missing.pcap").ok());
}

TEST(OusterCaptureBadInput, TruncatedPcapDecodesWhatCameBeforeAndNamesTheRecord) {
  const auto info = sensor(kLegacy32);
  auto bytes = read_bytes(capture(kLegacy32));
  bytes.resize(bytes.size() / 2 + 100);  // cut inside a record half-way through the frame
  ballast::test::TempDir dir("wire-pcap");
  write_bytes(dir.path() / "cut.pcap", bytes);
  OusterCaptureSummary summary;
  const auto frames = frames_of(dir.path() / "cut.pcap", info, &summary);
  EXPECT_NE(summary.read_error.find("cut.pcap: record 33: truncated dump file"), std::string::npos)
      << summary.read_error;
  EXPECT_EQ(summary.lidar_datagrams, 32U);
  ASSERT_EQ(frames.size(), 1U) << "the frame in progress is delivered, incomplete";
  EXPECT_EQ(frames[0].missing_columns, 512U);
  EXPECT_EQ(summary.frames_incomplete, 1U);
  EXPECT_NE(summary_warnings(summary, info, 7502).find("1 frame(s) incomplete (512 columns missing)"),
            std::string::npos);
}

TEST(OusterCaptureBadInput, MetadataMissingAKeyIsNamed) {
  auto meta = nlohmann::json::parse(read_bytes(metadata(kLegacy32)));
  meta.erase("beam_altitude_angles");
  auto info = ouster::parse_metadata(meta.dump(), "os1.json");
  ASSERT_FALSE(info.ok());
  EXPECT_NE(info.error().message.find("os1.json"), std::string::npos) << info.error().message;
  EXPECT_NE(info.error().message.find("beam_altitude_angles"), std::string::npos) << info.error().message;
}

TEST(OusterCaptureBadInput, NonOusterStreamOnTheLidarPortIsNamedNotDecoded) {
  const auto info = sensor(kLegacy32);
  PcapBytes file(1);
  for (int i = 0; i < 20; ++i) {
    UdpFrameSpec spec;
    spec.destination_port = 7502;
    spec.source_port = 5000;
    spec.ip_id = static_cast<std::uint16_t>(i);
    const std::vector<std::uint8_t> payload(100, static_cast<std::uint8_t>(i));  // e.g. some telemetry
    file.record(static_cast<std::uint64_t>(i) * 1000, build_udp_frames(spec, payload).at(0));
  }
  ballast::test::TempDir dir("wire-pcap");
  write_bytes(dir.path() / "other.pcap", file.bytes);
  OusterCaptureSummary summary;
  EXPECT_TRUE(frames_of(dir.path() / "other.pcap", info, &summary).empty());
  EXPECT_EQ(summary.lidar_datagrams, 20U);
  EXPECT_EQ(summary.rejected_lidar_datagrams(), 20U);
  const std::string w = summary_warnings(summary, info, 7502);
  EXPECT_NE(w.find("20 of 20 datagrams on UDP port 7502 are not lidar packets of this metadata (LEGACY, 32 beams: "
                   "6464 bytes expected, got 100)"),
            std::string::npos)
      << w;
}

TEST(OusterCaptureBadInput, RealCaptureWithTheOtherSensorsMetadataIsRefusedPacketByPacket) {
  OusterCaptureSummary summary;
  EXPECT_TRUE(frames_of(capture(kRng19128), sensor(kLegacy32), &summary).empty());
  EXPECT_EQ(summary.rejected_lidar_datagrams(), 64U);
  EXPECT_EQ(summary.last_wrong_size_bytes, 24832U);
}

TEST(UdpExtractor, SkipsOtherTrafficAndCountsIt) {
  UdpExtractor x(LinkType::kEthernet);
  UdpDatagram d;
  std::vector<std::uint8_t> arp(42, 0);
  arp[12] = 0x08;
  arp[13] = 0x06;
  EXPECT_FALSE(x.offer(0, arp, d));
  UdpFrameSpec spec;
  spec.destination_port = 7502;
  auto tcp = build_udp_frames(spec, std::vector<std::uint8_t>(30, 1)).at(0);
  tcp[14 + 9] = 6;  // protocol TCP (header checksum now wrong too: fix it up)
  tcp[14 + 10] = tcp[14 + 11] = 0;
  std::uint32_t sum = 0;
  for (int i = 0; i < 20; i += 2) sum += static_cast<std::uint32_t>((tcp[14 + i] << 8) | tcp[14 + i + 1]);
  while (sum >> 16) sum = (sum & 0xFFFF) + (sum >> 16);
  tcp[14 + 10] = static_cast<std::uint8_t>(~sum >> 8);
  tcp[14 + 11] = static_cast<std::uint8_t>(~sum);
  EXPECT_FALSE(x.offer(0, tcp, d));
  auto bad_checksum = build_udp_frames(spec, std::vector<std::uint8_t>(30, 1)).at(0);
  bad_checksum[14 + 8] ^= 0x01;  // TTL changed without the checksum
  EXPECT_FALSE(x.offer(0, bad_checksum, d));
  EXPECT_TRUE(x.offer(0, build_udp_frames(spec, std::vector<std::uint8_t>(30, 1)).at(0), d));
  EXPECT_EQ(d.destination_port, 7502);
  EXPECT_EQ(d.payload.size(), 30U);
  EXPECT_EQ(x.stats().not_ipv4, 1U);
  EXPECT_EQ(x.stats().not_udp, 1U);
  EXPECT_EQ(x.stats().bad_ip_header, 1U);
  EXPECT_EQ(x.stats().datagrams, 1U);
}

// The real capture as a host with a 1500-byte MTU would have captured it: every lidar packet in IPv4
// fragments, those of odd packets in reverse order and interleaved with the next packet's. Reassembled,
// it is the same frame.
TEST(UdpExtractor, FragmentedCaptureReassemblesToTheSameFrame) {
  const auto info = sensor(kRng19128);
  const auto records = ballast::test::read_pcap_udp(capture(kRng19128));
  ASSERT_EQ(records.size(), 74U);
  PcapBytes file(1);
  std::vector<std::vector<std::uint8_t>> held;  // fragments of the previous packet still to be written
  std::vector<std::vector<std::uint8_t>> ordered;
  std::uint64_t t_us = 1'000'000;
  std::size_t fragments = 0;
  for (std::size_t k = 0; k < records.size(); ++k) {
    UdpFrameSpec spec;
    spec.source = {169, 254, 1, 2};
    spec.destination = {169, 254, 1, 1};
    spec.source_port = 40000;
    spec.destination_port = records[k].destination_port;
    spec.ip_id = static_cast<std::uint16_t>(k);
    spec.mtu_bytes = 1500;
    auto frames = build_udp_frames(spec, records[k].payload);
    fragments += frames.size();
    if (k % 2 == 1) {
      std::reverse(frames.begin(), frames.end());
      held = std::move(frames);  // written interleaved with the next packet's fragments
      continue;
    }
    const std::size_t n = std::max(frames.size(), held.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (i < frames.size()) ordered.push_back(std::move(frames[i]));
      if (i < held.size()) ordered.push_back(std::move(held[i]));
    }
    held.clear();
  }
  for (auto& f : held) ordered.push_back(std::move(f));
  for (const auto& f : ordered) file.record(t_us++, f);
  EXPECT_GT(fragments, 64U * 16) << "24,832-byte packets need 17 fragments at MTU 1500";
  ballast::test::TempDir dir("wire-pcap");
  write_bytes(dir.path() / "fragmented.pcap", file.bytes);
  OusterCaptureSummary summary;
  const auto reference = frames_of(capture(kRng19128), info);
  const auto frames = frames_of(dir.path() / "fragmented.pcap", info, &summary);
  ASSERT_EQ(reference.size(), 1U);
  ASSERT_EQ(frames.size(), 1U);
  expect_same_frame(frames[0], reference[0]);
  EXPECT_EQ(summary.udp.reassembled, 64U) << "the IMU packets fit one fragment";
  EXPECT_EQ(summary.udp.fragments_bad + summary.udp.reassembly_expired, 0U);
  EXPECT_EQ(summary.imu_packets, 10U);
}

TEST(UdpExtractor, IncompleteAndOverlappingFragmentSetsAreCountedNotDelivered) {
  UdpFrameSpec spec;
  spec.destination_port = 9;
  spec.mtu_bytes = 100;
  const std::vector<std::uint8_t> payload(400, 7);
  auto frames = build_udp_frames(spec, payload);
  ASSERT_GE(frames.size(), 3U);
  UdpExtractor x(LinkType::kEthernet);
  UdpDatagram d;
  for (std::size_t i = 0; i + 1 < frames.size(); ++i) EXPECT_FALSE(x.offer(0, frames[i], d));  // last one lost
  spec.ip_id = 1;
  auto again = build_udp_frames(spec, payload);
  EXPECT_FALSE(x.offer(0, again[0], d));
  EXPECT_FALSE(x.offer(0, again[0], d));  // the same fragment twice: overlap
  x.finish();
  EXPECT_EQ(x.stats().fragments_bad, 1U);
  EXPECT_EQ(x.stats().reassembly_expired, 1U);
  EXPECT_EQ(x.stats().datagrams, 0U);
}

TEST(PcapWriter, WritesAFileLibpcapReadsBack) {
  ballast::test::TempDir dir("wire-pcap");
  auto writer = PcapWriter::create(dir.path() / "out.pcap");
  ASSERT_TRUE(writer.ok()) << writer.error().message;
  UdpFrameSpec spec;
  spec.destination_port = 7502;
  const std::vector<std::uint8_t> payload{1, 2, 3, 4, 5};
  ASSERT_TRUE(writer->write(1'650'000'000'123'456'000LL, build_udp_frames(spec, payload)[0]).ok());
  ASSERT_TRUE(writer->close().ok());
  const auto records = ballast::test::read_pcap_udp(dir.path() / "out.pcap");  // the tests' own reader
  ASSERT_EQ(records.size(), 1U);
  EXPECT_EQ(records[0].payload, payload);
  auto reader = PcapReader::open(dir.path() / "out.pcap");
  ASSERT_TRUE(reader.ok());
  PcapRecord r;
  ASSERT_EQ(reader->next(r), PcapReader::Next::kRecord);
  EXPECT_EQ(r.stamp_ns, 1'650'000'000'123'456'000LL);
  EXPECT_EQ(reader->next(r), PcapReader::Next::kEnd);
}

}  // namespace
}  // namespace ballast::wire
