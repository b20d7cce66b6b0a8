// Fuzz target: the wire tool's capture path — libpcap reading a file image (global header, record headers,
// link types), Ethernet/VLAN/IPv4 parsing, fragment reassembly, UDP, then the Ouster decoder. Seeds are
// small pcap images built here with the tool's own frame builder: one unfragmented and one fragmented
// lidar packet stream of a 16-beam LEGACY sensor, plus an IMU packet.
#include <cstring>

#include "drivers/ouster/ouster_packet_writer.hpp"
#include "fuzz_target.hpp"
#include "wire/ouster_capture.hpp"
#include "wire/pcap_file.hpp"
#include "wire/udp_frames.hpp"

namespace {

using namespace ballast;
namespace ouster = drivers::ouster;

ouster::SensorInfo sensor() {
  ouster::SensorInfo info;
  info.beams = 16;
  info.columns_per_frame = 64;
  info.columns_per_packet = 16;
  info.column_window_last = 63;
  for (int b = 0; b < 16; ++b) {
    info.beam_altitude_deg.push_back(15.0 - 2.0 * b);
    info.beam_azimuth_deg.push_back(b % 2 == 0 ? 3.0 : -3.0);
    info.pixel_shift_by_row.push_back(b % 4);
  }
  info.lidar_origin_to_beam_origin_mm = 27.67;
  return info;
}

void put32(std::vector<std::uint8_t>& v, std::uint32_t x) {
  for (int i = 0; i < 4; ++i) v.push_back(static_cast<std::uint8_t>(x >> (8 * i)));
}

std::vector<std::uint8_t> pcap_image(const std::vector<std::vector<std::uint8_t>>& frames) {
  std::vector<std::uint8_t> v;
  put32(v, 0xA1B2C3D4);
  v.push_back(2);
  v.push_back(0);
  v.push_back(4);
  v.push_back(0);
  put32(v, 0);
  put32(v, 0);
  put32(v, 65535);
  put32(v, 1);  // Ethernet
  std::uint32_t t = 0;
  for (const auto& f : frames) {
    put32(v, 1000);
    put32(v, t += 100);
    put32(v, static_cast<std::uint32_t>(f.size()));
    put32(v, static_cast<std::uint32_t>(f.size()));
    v.insert(v.end(), f.begin(), f.end());
  }
  return v;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const ouster::SensorInfo info = sensor();
  auto reader = wire::PcapReader::open_memory(std::span<const std::uint8_t>(data, size), "fuzz.pcap");
  if (!reader.ok()) return 0;
  wire::OusterCaptureHandlers handlers;
  volatile std::uint64_t sink = 0;
  handlers.on_frame = [&](const LidarScan& scan) { sink = sink + scan.range_mm[scan.size() - 1]; };
  wire::OusterCaptureDecoder decoder(info, {}, handlers);
  wire::UdpExtractor extractor(reader->link_type());
  wire::PcapRecord record;
  wire::UdpDatagram datagram;
  // Bounded: a fuzzer input is at most a few MB, each record consumes at least its 16-byte header.
  while (reader->next(record) == wire::PcapReader::Next::kRecord) {
    if (extractor.offer(record.stamp_ns, record.bytes, datagram)) {
      decoder.offer(datagram.destination_port, datagram.payload, datagram.stamp_ns);
    }
  }
  extractor.finish();
  decoder.finish();
  (void)wire::summary_warnings(decoder.summary(), info, 7502);
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  const ouster::SensorInfo info = sensor();
  LidarScan scan;
  scan.reset(info.beams, info.columns_per_frame);
  for (std::size_t i = 0; i < scan.size(); ++i) {
    scan.range_mm[i] = static_cast<std::uint32_t>(1000 + i);
    scan.near_ir[i] = static_cast<std::uint16_t>(i);
  }
  for (std::size_t c = 0; c < scan.columns; ++c) {
    scan.column_valid[c] = 1;
    scan.column_stamp_ns[c] = static_cast<TimeNs>(c) * 1000;
  }
  scan.frame_id = 7;
  const ouster::PacketWriter writer(info);
  std::vector<std::uint8_t> packet(writer.layout().packet_bytes);
  std::vector<std::vector<std::uint8_t>> whole;
  std::vector<std::vector<std::uint8_t>> fragmented;
  for (std::uint16_t first = 0; first < info.columns_per_frame; first = static_cast<std::uint16_t>(first + 16)) {
    (void)writer.write_lidar_packet(scan, first, packet);
    wire::UdpFrameSpec spec;
    spec.destination_port = 7502;
    spec.ip_id = first;
    whole.push_back(wire::build_udp_frames(spec, packet).at(0));
    spec.mtu_bytes = 576;
    for (auto& f : wire::build_udp_frames(spec, packet)) fragmented.push_back(std::move(f));
  }
  ouster::OusterImuSample imu;
  imu.accel_sensor_mps2 = Eigen::Vector3d(0, 0, 9.81);
  std::array<std::uint8_t, ouster::kImuPacketBytes> imu_bytes{};
  (void)writer.write_imu_packet(imu, imu_bytes);
  wire::UdpFrameSpec imu_spec;
  imu_spec.destination_port = 7503;
  whole.push_back(wire::build_udp_frames(imu_spec, imu_bytes).at(0));
  return {pcap_image(whole), pcap_image(fragmented)};
}
