#include "wire/ouster_capture.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

namespace ballast::wire {

namespace ouster = drivers::ouster;

OusterCaptureDecoder::OusterCaptureDecoder(const ouster::SensorInfo& info, const OusterPorts& ports,
                                           OusterCaptureHandlers handlers)
    : info_(info),
      lidar_port_(ports.lidar.value_or(info.udp_port_lidar)),
      imu_port_(ports.imu.value_or(info.udp_port_imu)),
      handlers_(std::move(handlers)),
      assembler_(info, *this) {
  scan_.reset(info.beams, info.columns_per_frame);
}

void OusterCaptureDecoder::offer(std::uint16_t destination_port, std::span<const std::uint8_t> payload,
                                 TimeNs stamp_ns) {
  ++summary_.udp_datagrams;
  if (destination_port == lidar_port_) {
    ++summary_.lidar_datagrams;
    if (assembler_.add_packet(payload) == ouster::PacketError::kWrongSize) {
      summary_.last_wrong_size_bytes = payload.size();
    }
  } else if (destination_port == imu_port_) {
    ++summary_.imu_datagrams;
    ouster::OusterImuSample sample;
    if (ouster::parse_imu_packet(payload, info_, sample)) {
      sample.receive_ns = stamp_ns;
      ++summary_.imu_packets;
      accel_sum_g_ += sample.accel_sensor_mps2.norm() / ouster::kStandardGravityMps2;
      if (handlers_.on_imu) handlers_.on_imu(sample);
    } else {
      ++summary_.imu_rejected;
    }
  } else {
    ++summary_.other_datagrams;
  }
}

void OusterCaptureDecoder::publish_scan(LidarScan& scan) {
  ++summary_.frames;
  if (scan.complete()) {
    ++summary_.frames_complete;
  } else {
    ++summary_.frames_incomplete;
  }
  for (const std::uint32_t r : scan.range_mm) summary_.valid_returns += r != 0 ? 1U : 0U;
  if (handlers_.on_frame) handlers_.on_frame(scan);
}

void OusterCaptureDecoder::finish() { assembler_.flush(); }

OusterCaptureSummary OusterCaptureDecoder::summary() const {
  OusterCaptureSummary s = summary_;
  s.assembler = assembler_.stats();
  s.imu_mean_accel_g = s.imu_packets == 0 ? 0.0 : accel_sum_g_ / static_cast<double>(s.imu_packets);
  return s;
}

Result<OusterCaptureSummary> decode_ouster_pcap(const std::filesystem::path& pcap, const ouster::SensorInfo& info,
                                                const OusterPorts& ports, const OusterCaptureHandlers& handlers) {
  auto reader = PcapReader::open(pcap);
  if (!reader.ok()) return reader.error();
  OusterCaptureDecoder decoder(info, ports, handlers);
  UdpExtractor extractor(reader->link_type());
  PcapRecord record;
  UdpDatagram datagram;
  PcapReader::Next next;
  while ((next = reader->next(record)) == PcapReader::Next::kRecord) {
    if (extractor.offer(record.stamp_ns, record.bytes, datagram)) {
      decoder.offer(datagram.destination_port, datagram.payload, datagram.stamp_ns);
    }
  }
  extractor.finish();
  decoder.finish();
  OusterCaptureSummary summary = decoder.summary();
  summary.pcap_records = reader->records();
  summary.udp = extractor.stats();
  if (next == PcapReader::Next::kError) summary.read_error = reader->error();
  return summary;
}

std::string summary_json(const OusterCaptureSummary& s, const ouster::SensorInfo& info) {
  const auto& a = s.assembler;
  nlohmann::ordered_json j;
  j["sensor"] = {{"product_line", info.product_line},
                 {"serial", info.serial_number},
                 {"profile", ouster::to_string(info.profile)},
                 {"beams", info.beams},
                 {"columns_per_frame", info.columns_per_frame}};
  j["pcap_records"] = s.pcap_records;
  j["udp_datagrams"] = s.udp_datagrams;
  j["packets"] = {{"lidar", s.lidar_datagrams},
                  {"lidar_rejected", s.rejected_lidar_datagrams()},
                  {"imu", s.imu_packets},
                  {"imu_rejected", s.imu_rejected},
                  {"other_ports", s.other_datagrams}};
  j["frames"] = {{"total", s.frames}, {"complete", s.frames_complete}, {"incomplete", s.frames_incomplete}};
  j["valid_returns"] = s.valid_returns;
  j["drops"] = {{"frames_skipped", a.frames_skipped},
                {"missing_columns", a.missing_columns},
                {"late_packets", a.packets_late},
                {"duplicate_columns", a.columns_duplicate},
                {"out_of_order_columns", a.columns_out_of_order},
                {"invalid_columns", a.columns_invalid_status},
                {"bad_measurement_ids", a.columns_bad_measurement_id},
                {"init_id_mismatch", a.packets_init_id_mismatch}};
  j["ip"] = {{"fragments", s.udp.fragments},
             {"reassembled", s.udp.reassembled},
             {"fragments_bad", s.udp.fragments_bad},
             {"reassembly_expired", s.udp.reassembly_expired},
             {"truncated_frames", s.udp.truncated_frames},
             {"not_ipv4", s.udp.not_ipv4},
             {"not_udp", s.udp.not_udp},
             {"bad_ip_header", s.udp.bad_ip_header}};
  if (s.imu_packets > 0) j["imu_mean_accel_g"] = std::round(s.imu_mean_accel_g * 1e4) / 1e4;
  if (!s.read_error.empty()) j["read_error"] = s.read_error;
  return j.dump();
}

std::string summary_warnings(const OusterCaptureSummary& s, const ouster::SensorInfo& info, std::uint16_t lidar_port) {
  std::string out;
  const std::string port = std::to_string(lidar_port);
  if (s.rejected_lidar_datagrams() > 0) {
    const ouster::PacketLayout layout = ouster::PacketLayout::for_sensor(info);
    out += std::to_string(s.rejected_lidar_datagrams()) + " of " + std::to_string(s.lidar_datagrams) +
           " datagrams on UDP port " + port + " are not lidar packets of this metadata (" +
           ouster::to_string(info.profile) + ", " + std::to_string(info.beams) +
           " beams: " + std::to_string(layout.packet_bytes) + " bytes expected";
    if (s.last_wrong_size_bytes > 0) out += ", got " + std::to_string(s.last_wrong_size_bytes);
    out += "): another sensor, profile or program on the port?\n";
  }
  if (s.lidar_datagrams == 0) {
    out += "no UDP datagrams to port " + port + " in the capture (" + std::to_string(s.udp_datagrams) +
           " datagrams on other ports); wrong capture or --lidar-port?\n";
  }
  if (s.frames_incomplete > 0) {
    out += std::to_string(s.frames_incomplete) + " frame(s) incomplete (" +
           std::to_string(s.assembler.missing_columns) + " columns missing)\n";
  }
  return out;
}

}  // namespace ballast::wire
