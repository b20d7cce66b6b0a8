// ballast-wire: record, decode and replay what crosses the wires (docs/wire-tools.md).
//   ballast-wire ouster decode|record|replay|map …   Ouster lidar captures (pcap)
//   ballast-wire mavlink decode|encode …             MAVLink 2 logs (.tlog, raw) and frames
//   ballast-wire dronecan decode FILE.log            candump -L logs
//   ballast-wire vn100 decode FILE.bin               VN-100 byte streams → CSV
// Built on the flight drivers (drivers/), so a capture decodes exactly as ballast-fc would read it.
// Exit status: 0 done, 1 the input could not be used (message on stderr), 2 a bad command line.
#include <array>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/options.hpp"
#include "drivers/autopilot/mavlink_codec.hpp"
#include "drivers/ouster/ouster_metadata.hpp"
#include "wire/candump_log.hpp"
#include "wire/capture_map.hpp"
#include "wire/dronecan_json.hpp"
#include "wire/mavlink_json.hpp"
#include "wire/mavlink_log.hpp"
#include "wire/ouster_capture.hpp"
#include "wire/scan_files.hpp"
#include "wire/udp_capture.hpp"
#include "wire/vn100_csv.hpp"

namespace {

using namespace ballast;
namespace fs = std::filesystem;
using nlohmann::ordered_json;
using Outcome = cli::Options::Outcome;

std::atomic<bool> g_stop{false};

/// Seconds for a summary, to the microsecond.
double seconds(TimeNs ns) { return std::round(ns_to_seconds(ns) * 1e6) / 1e6; }
extern "C" void on_signal(int /*signal*/) { g_stop.store(true); }

/// Parses; returns -1 to run, else the exit status.
int parse(cli::Options& options, int argc, const char* const* argv) {
  switch (options.parse(argc, argv)) {
    case Outcome::kExitOk:
      return 0;
    case Outcome::kExitError:
      return 2;
    case Outcome::kRun:
      break;
  }
  return -1;
}

bool read_file(const cli::Options& options, const std::string& path, std::vector<std::uint8_t>& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    options.error(path + ": cannot open");
    return false;
  }
  std::ostringstream text;  // (istreambuf_iterator trips g++ 12's -Wnull-dereference at -O2)
  text << in.rdbuf();
  const std::string bytes = std::move(text).str();
  out.assign(bytes.begin(), bytes.end());
  if (in.bad()) {
    options.error(path + ": read error");
    return false;
  }
  return true;
}

std::optional<drivers::ouster::SensorInfo> load_meta(const cli::Options& options) {
  if (!options.has("meta")) {
    options.error("--meta META.json is required (the sensor's metadata: beams, profile, intrinsics)");
    return std::nullopt;
  }
  auto info = drivers::ouster::load_metadata(options.get("meta"));
  if (!info.ok()) {
    options.error(info.error().message);
    return std::nullopt;
  }
  return info.value();
}

/// --lidar-port / --imu-port overrides; false (after a message) on a bad number.
bool read_ports(const cli::Options& options, wire::OusterPorts& ports) {
  for (const char* name : {"lidar-port", "imu-port"}) {
    if (!options.has(name)) continue;
    const auto v = options.get_int(name);
    if (!v || *v < 1 || *v > 65535) {
      if (v) options.error(std::string("--") + name + " must be a port number in 1…65535");
      return false;
    }
    (std::string(name) == "lidar-port" ? ports.lidar : ports.imu) = static_cast<std::uint16_t>(*v);
  }
  return true;
}

void report_capture_problems(const cli::Options& options, const wire::OusterCaptureSummary& summary,
                             const drivers::ouster::SensorInfo& info, std::uint16_t lidar_port) {
  std::istringstream warnings(wire::summary_warnings(summary, info, lidar_port));
  for (std::string line; std::getline(warnings, line);) options.error(line);
}

// ---- ouster --------------------------------------------------------------------------------------------

int ouster_decode(int argc, const char* const* argv) {
  cli::Options options("ballast-wire ouster decode",
                       "decode an Ouster pcap capture: per frame a PLY point cloud, range and near-IR pictures",
                       "FILE.pcap --meta META.json --out DIR [options]");
  options.positional("FILE.pcap", "libpcap capture (Ethernet / Linux SLL / raw IP; IP fragments reassembled)")
      .value("meta", "META.json", "the sensor's metadata (beams, profile, intrinsics, UDP ports)")
      .value("out", "DIR", "output folder (created)")
      .value("lidar-port", "P", "lidar UDP port in the capture (default: the metadata's, else 7502)")
      .value("imu-port", "P", "IMU UDP port in the capture (default: the metadata's, else 7503)")
      .flag("no-ply", "skip the point clouds (pictures and summary only)")
      .epilog(
          "Writes DIR/frame_<id>.ply (x y z in m, sensor frame; range_mm, reflectivity, signal, near_ir, ring,\n"
          "column; no-returns left out), DIR/frame_<id>_range.png and DIR/frame_<id>_nearir.png (destaggered),\n"
          "DIR/imu.csv when the capture holds IMU packets, and prints a JSON summary (packets, frames,\n"
          "complete/incomplete, valid returns, IMU packets, drops). Exit 1 when no frame decodes.\n\n"
          "Example: ballast-wire ouster decode ../shared/data/ouster/OS-1-32-G_v2.1.1_1024x10.pcap \\\n"
          "           --meta ../shared/data/ouster/OS-1-32-G_v2.1.1_1024x10.json --out out/os1");
  if (const int rc = parse(options, argc, argv); rc >= 0) return rc;
  if (!options.has("out")) {
    options.error("--out DIR is required");
    return 2;
  }
  wire::OusterPorts ports;
  if (!read_ports(options, ports)) return 2;
  const auto info = load_meta(options);
  if (!info) return 1;
  const fs::path out = options.get("out");
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) {
    options.error(out.string() + ": cannot create (" + ec.message() + ")");
    return 1;
  }
  const bool ply = !options.has("no-ply");
  std::string write_error;
  std::ofstream imu_csv;
  wire::OusterCaptureHandlers handlers;
  handlers.on_frame = [&](const LidarScan& scan) {
    const std::string stem = (out / ("frame_" + std::to_string(scan.frame_id))).string();
    Status s;
    if (ply) s = wire::write_frame_ply(scan, stem + ".ply");
    if (s.ok()) s = wire::write_png(wire::range_image(scan, *info), stem + "_range.png");
    if (s.ok()) s = wire::write_png(wire::near_ir_image(scan, *info), stem + "_nearir.png");
    if (!s.ok() && write_error.empty()) write_error = s.error().message;
  };
  handlers.on_imu = [&](const drivers::ouster::OusterImuSample& m) {
    if (!imu_csv.is_open()) {
      imu_csv.open(out / "imu.csv");
      imu_csv << "sys_ns,accel_ns,gyro_ns,accel_x_mps2,accel_y_mps2,accel_z_mps2,gyro_x_radps,gyro_y_radps,"
                 "gyro_z_radps\n";
    }
    imu_csv << m.sys_timestamp_ns << ',' << m.accel_timestamp_ns << ',' << m.gyro_timestamp_ns << ','
            << m.accel_sensor_mps2.x() << ',' << m.accel_sensor_mps2.y() << ',' << m.accel_sensor_mps2.z() << ','
            << m.gyro_sensor_radps.x() << ',' << m.gyro_sensor_radps.y() << ',' << m.gyro_sensor_radps.z() << '\n';
  };
  auto summary = wire::decode_ouster_pcap(options.positionals()[0], *info, ports, handlers);
  if (!summary.ok()) {
    options.error(summary.error().message);
    return 1;
  }
  std::cout << wire::summary_json(*summary, *info) << std::endl;
  report_capture_problems(options, *summary, *info, ports.lidar.value_or(info->udp_port_lidar));
  if (!write_error.empty()) {
    options.error(write_error);
    return 1;
  }
  if (!summary->read_error.empty()) {
    options.error(summary->read_error);
    return 1;
  }
  return summary->frames == 0 ? 1 : 0;
}

/// "7502,7503" → ports.
bool parse_port_list(const cli::Options& options, const std::string& text, std::vector<std::uint16_t>& ports) {
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0' || v < 0 || v > 65535) {
      options.error("--port: '" + item + "' is not a port number in 0…65535");
      return false;
    }
    ports.push_back(static_cast<std::uint16_t>(v));
  }
  if (ports.empty()) options.error("--port needs at least one port");
  return !ports.empty();
}

int ouster_record(int argc, const char* const* argv) {
  cli::Options options("ballast-wire ouster record", "record UDP datagrams (a sensor's packets) into a pcap file",
                       "--port P[,Q] --out FILE.pcap [options]");
  options.value("port", "P[,Q]", "UDP port(s) to listen on, e.g. 7502,7503 (lidar and IMU)")
      .value("out", "FILE.pcap", "capture file to write (Ethernet/IPv4/UDP, as a wire capture)")
      .value("seconds", "S", "stop after S seconds (default: at Ctrl-C)")
      .value("count", "N", "stop after N datagrams")
      .value("bind", "ADDR", "local IPv4 address to bind", "0.0.0.0")
      .epilog(
          "Plain UDP sockets: no root or capture privileges needed. Each datagram is written with its source\n"
          "address and the kernel receive time; the file opens in Wireshark, tcpdump -r and the Ouster SDK.\n\n"
          "Example: ballast-wire ouster record --port 7502,7503 --out flight.pcap --seconds 60");
  if (const int rc = parse(options, argc, argv); rc >= 0) return rc;
  if (!options.has("port") || !options.has("out")) {
    options.error("--port and --out are required");
    return 2;
  }
  wire::RecordOptions record;
  if (!parse_port_list(options, options.get("port"), record.ports)) return 2;
  record.bind_address = options.get("bind");
  if (options.has("seconds")) {
    const auto s = options.get_double("seconds");
    if (!s || !(*s > 0)) {
      if (s) options.error("--seconds must be > 0");
      return 2;
    }
    record.duration_ns = seconds_to_ns(*s);
  }
  if (options.has("count")) {
    const auto n = options.get_int("count");
    if (!n || *n < 1) {
      if (n) options.error("--count must be >= 1");
      return 2;
    }
    record.max_datagrams = static_cast<std::uint64_t>(*n);
  }
  record.stop = &g_stop;
  record.on_ready = [](std::span<const std::uint16_t> ports) {
    std::string list;
    for (const auto p : ports) list += (list.empty() ? "" : ",") + std::to_string(p);
    std::cerr << "ballast-wire ouster record: listening on " << list << std::endl;
  };
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  auto stats = wire::record_udp(record, options.get("out"));
  if (!stats.ok()) {
    options.error(stats.error().message);
    return 1;
  }
  ordered_json j = {{"file", options.get("out")},
                    {"datagrams", stats->datagrams},
                    {"bytes", stats->bytes},
                    {"truncated", stats->truncated},
                    {"seconds", seconds(stats->elapsed_ns)}};
  std::cout << j.dump() << std::endl;
  return 0;
}

int ouster_replay(int argc, const char* const* argv) {
  cli::Options options("ballast-wire ouster replay", "send a capture's UDP datagrams again, with their timing",
                       "FILE.pcap --to HOST:PORT [options]");
  options.positional("FILE.pcap", "libpcap capture")
      .value("to", "HOST:PORT", "where the lidar datagrams go (e.g. 127.0.0.1:7502 for ballast-fc)")
      .value("port", "P", "the capture's lidar port: datagrams sent to it go to --to", "7502")
      .value("imu-to", "HOST:PORT", "where the IMU datagrams go (default: not sent)")
      .value("imu-port", "P", "the capture's IMU port", "7503")
      .value("rate", "R", "speed: 1 = original timing, 2 = twice as fast, 0 = as fast as possible", "1")
      .flag("loop", "start again at the end (until Ctrl-C)")
      .epilog(
          "Datagrams to other ports are counted and not sent. Timing follows the capture's time stamps on\n"
          "absolute deadlines (no drift); with --loop the next pass follows after one mean packet gap.\n\n"
          "Example: ballast-wire ouster replay ../shared/data/ouster/OS-2-128-U1_v2.3.0_1024x10.pcap \\\n"
          "           --to 127.0.0.1:7502 --imu-to 127.0.0.1:7503 --loop");
  if (const int rc = parse(options, argc, argv); rc >= 0) return rc;
  if (!options.has("to")) {
    options.error("--to HOST:PORT is required");
    return 2;
  }
  wire::ReplayOptions replay;
  const auto port = options.get_int("port");
  const auto imu_port = options.get_int("imu-port");
  const auto rate = options.get_double("rate");
  if (!port || !imu_port || !rate) return 2;
  if (*port < 1 || *port > 65535 || *imu_port < 1 || *imu_port > 65535) {
    options.error("--port and --imu-port must be port numbers in 1…65535");
    return 2;
  }
  if (!(*rate >= 0) || !std::isfinite(*rate)) {
    options.error("--rate must be a number >= 0");
    return 2;
  }
  auto to = wire::parse_host_port(options.get("to"));
  if (!to.ok()) {
    options.error("--to: " + to.error().message);
    return 2;
  }
  replay.targets.push_back({static_cast<std::uint16_t>(*port), *to});
  if (options.has("imu-to")) {
    auto imu_to = wire::parse_host_port(options.get("imu-to"));
    if (!imu_to.ok()) {
      options.error("--imu-to: " + imu_to.error().message);
      return 2;
    }
    replay.targets.push_back({static_cast<std::uint16_t>(*imu_port), *imu_to});
  }
  replay.rate = *rate;
  replay.loop = options.has("loop");
  replay.stop = &g_stop;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  auto stats = wire::replay_pcap(options.positionals()[0], replay);
  if (!stats.ok()) {
    options.error(stats.error().message);
    return 1;
  }
  ordered_json j = {{"sent", stats->datagrams_sent},         {"other_ports", stats->other_ports},
                    {"send_errors", stats->send_errors},     {"passes", stats->passes},
                    {"seconds", seconds(stats->elapsed_ns)}, {"capture_seconds", seconds(stats->capture_span_ns)}};
  std::cout << j.dump() << std::endl;
  if (!stats->read_error.empty()) {
    options.error(stats->read_error);
    return 1;
  }
  return stats->datagrams_sent == 0 ? 1 : 0;
}

int ouster_map(int argc, const char* const* argv) {
  cli::Options options("ballast-wire ouster map", "integrate a capture's frames into the voxel map, write a .bt",
                       "FILE.pcap --meta META.json --out map.bt [options]");
  options.positional("FILE.pcap", "libpcap capture")
      .value("meta", "META.json", "the sensor's metadata")
      .value("out", "map.bt", "OctoMap binary tree to write (opens in octovis)")
      .value("res", "M", "voxel edge in metres", "0.05")
      .value("max-range", "M", "returns beyond carve free space only; also bounds the map", "10")
      .value("min-range", "M", "closer returns are dropped", "0")
      .value("poses", "FILE", "one pose per frame: 'x y z qw qx qy qz' (sensor → world, ENU); default: origin")
      .value("lidar-port", "P", "lidar UDP port in the capture (default: the metadata's)")
      .epilog(
          "The same VoxelMap::integrate_scan as the flight program's mapping task. Prints a JSON summary\n"
          "(frames, returns integrated, occupied / free voxels, map bounds).\n\n"
          "Example: ballast-wire ouster map ../shared/data/ouster/OS-1-32-G_v2.1.1_1024x10.pcap \\\n"
          "           --meta ../shared/data/ouster/OS-1-32-G_v2.1.1_1024x10.json --out os1.bt --res 0.1");
  if (const int rc = parse(options, argc, argv); rc >= 0) return rc;
  if (!options.has("out")) {
    options.error("--out map.bt is required");
    return 2;
  }
  wire::CaptureMapOptions map;
  if (!read_ports(options, map.ports)) return 2;
  const auto res = options.get_double("res");
  const auto max_range = options.get_double("max-range");
  const auto min_range = options.get_double("min-range");
  if (!res || !max_range || !min_range) return 2;
  if (!(*res >= 0.01 && *res <= 1.0) || !(*max_range > 0 && *max_range <= 200) || !(*min_range >= 0) ||
      *min_range >= *max_range) {
    options.error("--res must be in [0.01, 1] m, --max-range in (0, 200] m, 0 <= --min-range < --max-range");
    return 2;
  }
  map.resolution_m = *res;
  map.max_range_m = *max_range;
  map.min_range_m = *min_range;
  const auto info = load_meta(options);
  if (!info) return 1;
  if (options.has("poses")) {
    auto poses = wire::load_pose_file(options.get("poses"));
    if (!poses.ok()) {
      options.error(poses.error().message);
      return 1;
    }
    map.poses = std::move(poses).value();
  }
  std::ofstream bt(options.get("out"), std::ios::binary);
  if (!bt) {
    options.error(options.get("out") + ": cannot create");
    return 1;
  }
  auto summary = wire::map_ouster_pcap(options.positionals()[0], *info, map, bt);
  if (!summary.ok()) {
    options.error(summary.error().message);
    return 1;
  }
  bt.close();
  if (!bt) {
    options.error(options.get("out") + ": write error");
    return 1;
  }
  const auto& s = *summary;
  auto mm = [](double m) { return std::round(m * 1e3) / 1e3; };
  ordered_json j = {{"file", options.get("out")},
                    {"frames", s.frames},
                    {"frames_integrated", s.frames_integrated},
                    {"frames_refused", s.frames_refused},
                    {"returns_integrated", s.returns_integrated},
                    {"resolution_m", *res},
                    {"voxels", s.voxels},
                    {"occupied_voxels", s.occupied_voxels},
                    {"free_voxels", s.free_voxels},
                    {"bounds_min_m", {mm(s.bounds_min_m.x()), mm(s.bounds_min_m.y()), mm(s.bounds_min_m.z())}},
                    {"bounds_max_m", {mm(s.bounds_max_m.x()), mm(s.bounds_max_m.y()), mm(s.bounds_max_m.z())}}};
  std::cout << j.dump() << std::endl;
  report_capture_problems(options, s.capture, *info, map.ports.lidar.value_or(info->udp_port_lidar));
  return 0;
}

// ---- mavlink -------------------------------------------------------------------------------------------

ordered_json entry_json(const wire::MavlinkLogEntry& e) {
  using Kind = wire::MavlinkLogEntry::Kind;
  ordered_json j;
  if (e.time_us) j["t_us"] = *e.time_us;
  j["offset"] = e.offset;
  if (e.kind == Kind::kMavlink1) j["mavlink"] = 1;
  j["seq"] = e.frame.seq;
  j["sysid"] = e.frame.sysid;
  j["compid"] = e.frame.compid;
  j["msgid"] = e.frame.msgid;
  const wire::MavlinkMessageCodec* codec = wire::find_mavlink_codec(e.frame.msgid);
  j["name"] = codec != nullptr && e.kind != Kind::kMavlink1 ? ordered_json(codec->name) : ordered_json(nullptr);
  switch (e.kind) {
    case Kind::kMessage:
      if (codec != nullptr) j["fields"] = codec->to_json(e.frame.payload.data());
      if ((e.frame.incompat_flags & drivers::mavlink::kIncompatSigned) != 0) j["signed"] = true;
      break;
    case Kind::kBadCrc:
      j["error"] = "bad CRC";
      break;
    case Kind::kUnknown:
      j["unknown"] = true;
      j["len"] = e.frame.len;
      break;
    case Kind::kMavlink1:
      j["len"] = e.frame.len;
      break;
    case Kind::kIncompatible:
      j["error"] = "unsupported incompat_flags (dropped by the driver)";
      break;
  }
  return j;
}

int mavlink_decode(int argc, const char* const* argv) {
  cli::Options options("ballast-wire mavlink decode", "list the MAVLink frames of a .tlog or a raw byte stream",
                       "FILE.tlog|FILE.bin [options]");
  options.positional("FILE", ".tlog (u64 big-endian µs before each frame) or raw bytes")
      .value("format", "tlog|raw", "file format (default: tlog for *.tlog, raw otherwise)")
      .epilog(
          "Prints one JSON object per frame: known messages with their fields (names as in the MAVLink XML),\n"
          "bad checksums as {\"error\":\"bad CRC\"}, messages the driver does not know with their id\n"
          "({\"unknown\":true}), MAVLink 1 frames; then a summary object on stderr. Supported messages:\n" +
          wire::mavlink_codec_names() + ".");
  if (const int rc = parse(options, argc, argv); rc >= 0) return rc;
  const std::string path = options.positionals()[0];
  std::string format = options.get("format");
  if (format.empty()) format = fs::path(path).extension() == ".tlog" ? "tlog" : "raw";
  if (format != "tlog" && format != "raw") {
    options.error("--format must be tlog or raw, got '" + format + "'");
    return 2;
  }
  std::vector<std::uint8_t> bytes;
  if (!read_file(options, path, bytes)) return 1;
  const auto stats =
      wire::read_mavlink_log(bytes, format == "tlog" ? wire::MavlinkLogFormat::kTlog : wire::MavlinkLogFormat::kRaw,
                             [](const wire::MavlinkLogEntry& e) { std::cout << entry_json(e).dump() << '\n'; });
  std::cout.flush();
  ordered_json summary = {{"file", path},
                          {"format", format},
                          {"messages", stats.messages},
                          {"bad_crc", stats.bad_crc},
                          {"unknown", stats.unknown},
                          {"mavlink1", stats.mavlink1},
                          {"incompatible", stats.incompatible},
                          {"garbage_bytes", stats.garbage_bytes},
                          {"truncated_tail_bytes", stats.truncated_tail}};
  std::cerr << summary.dump() << std::endl;
  return 0;
}

int mavlink_encode(int argc, const char* const* argv) {
  cli::Options options("ballast-wire mavlink encode", "encode one MAVLink 2 frame from JSON fields, print it as hex",
                       "NAME --json '{...}' [options]");
  options.positional("NAME", "message name, e.g. HEARTBEAT (" + wire::mavlink_codec_names() + ")")
      .value("json", "OBJECT", "the fields as a JSON object; fields left out keep their defaults", "{}")
      .value("sysid", "N", "system id", "1")
      .value("compid", "N", "component id", "1")
      .value("seq", "N", "sequence number", "0")
      .epilog(
          "Prints the frame (0xFD … checksum) as hex on one line. Field names and units as in the MAVLink XML;\n"
          "floats may be \"NaN\", \"inf\" or \"-inf\". An unknown field or an out-of-range value is refused.\n\n"
          "Example: ballast-wire mavlink encode HEARTBEAT --json '{\"type\":2,\"autopilot\":12}'");
  if (const int rc = parse(options, argc, argv); rc >= 0) return rc;
  const std::string name = options.positionals()[0];
  const wire::MavlinkMessageCodec* codec = wire::find_mavlink_codec(name);
  if (codec == nullptr) {
    options.error("unknown message '" + name + "' (known: " + wire::mavlink_codec_names() + ")");
    return 1;
  }
  const nlohmann::json fields = nlohmann::json::parse(options.get("json"), nullptr, false);
  if (fields.is_discarded()) {
    options.error("--json is not valid JSON: " + options.get("json"));
    return 1;
  }
  auto payload = codec->from_json(fields);
  if (!payload.ok()) {
    options.error(std::string(codec->name) + ": " + payload.error().message);
    return 1;
  }
  drivers::mavlink::FrameHeader header;
  for (const auto& [key, target] : {std::pair<const char*, std::uint8_t*>{"sysid", &header.sysid},
                                    {"compid", &header.compid},
                                    {"seq", &header.seq}}) {
    const auto v = options.get_int(key);
    if (!v || *v < 0 || *v > 255) {
      if (v) options.error(std::string("--") + key + " must be in 0…255");
      return 2;
    }
    *target = static_cast<std::uint8_t>(*v);
  }
  std::array<std::uint8_t, drivers::mavlink::kMaxFrameBytes> frame{};
  const std::size_t n = drivers::mavlink::encode_frame(codec->id, codec->crc_extra, *payload, header, frame);
  std::string hex;
  for (std::size_t i = 0; i < n; ++i) {
    char b[3];
    std::snprintf(b, sizeof b, "%02x", frame[i]);
    hex += b;
  }
  std::cout << hex << std::endl;
  return 0;
}

// ---- dronecan ------------------------------------------------------------------------------------------

int dronecan_decode(int argc, const char* const* argv) {
  cli::Options options("ballast-wire dronecan decode", "reassemble and decode the DroneCAN transfers of a candump log",
                       "FILE.log");
  options.positional("FILE.log", "candump -L log: '(seconds.micros) iface ID#DATA' per line")
      .epilog(
          "Prints one JSON object per transfer: type (DSDL name), type id, source node, transfer id and the\n"
          "fields of the types the driver knows (NodeStatus, BatteryInfo, esc.Status); transfers of other types\n"
          "with their type id; refused transfers (CRC mismatch, toggle error, …) and malformed lines as\n"
          "{\"error\":…} with their line number; then a summary object on stderr.\n\n"
          "Record one with can-utils: candump -L can0 > bus.log");
  if (const int rc = parse(options, argc, argv); rc >= 0) return rc;
  const std::string path = options.positionals()[0];
  std::vector<std::uint8_t> bytes;
  if (!read_file(options, path, bytes)) return 1;
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const auto stats = wire::decode_dronecan_log(text, [&](const wire::DronecanLogEvent& e) {
    using Kind = wire::DronecanLogEvent::Kind;
    ordered_json j;
    j["line"] = e.line;
    if (e.kind == Kind::kError && e.interface.empty()) {
      j["error"] = path + ":" + std::to_string(e.line) + ": " + e.message;
      std::cout << j.dump() << '\n';
      return;
    }
    j["t_us"] = e.stamp_ns / kNsPerUs;
    j["iface"] = e.interface;
    const char* name = e.id.service ? nullptr : wire::dronecan_type_name(e.id.data_type_id);
    j["type"] = name != nullptr ? ordered_json(name) : ordered_json(nullptr);
    j["type_id"] = e.id.data_type_id;
    if (e.id.service) {
      j["service"] = true;
      j["request"] = e.id.request;
      j["destination"] = e.id.destination;
    }
    j["source"] = e.id.source;
    j["priority"] = e.id.priority;
    j["transfer_id"] = e.transfer_id;
    if (e.kind == Kind::kTransfer) {
      j["bytes"] = e.transfer.payload.size();
      std::string error;
      auto fields = wire::dronecan_fields(e.id.data_type_id, e.transfer.payload, error);
      if (!fields.is_null()) {
        j["fields"] = std::move(fields);
      } else {
        j["error"] = error;
      }
    } else if (e.kind == Kind::kUnknownType) {
      j["unknown"] = true;
    } else {
      j["error"] = e.message;
    }
    std::cout << j.dump() << '\n';
  });
  std::cout.flush();
  const auto& r = stats.reassembler;
  ordered_json summary = {{"file", path},
                          {"lines", stats.lines},
                          {"frames", stats.frames},
                          {"transfers", stats.transfers},
                          {"unknown_type_transfers", stats.unknown_type_transfers},
                          {"bad_crc", r.bad_crc},
                          {"toggle_errors", r.toggle_errors},
                          {"missing_start", r.missing_start},
                          {"timeouts", r.timeouts},
                          {"malformed_lines", stats.malformed_lines},
                          {"error_frames", stats.error_frames},
                          {"standard_frames", stats.standard_frames},
                          {"canfd_lines", stats.canfd_lines}};
  std::cerr << summary.dump() << std::endl;
  return 0;
}

// ---- vn100 ---------------------------------------------------------------------------------------------

int vn100_decode(int argc, const char* const* argv) {
  cli::Options options("ballast-wire vn100 decode", "VN-100 binary output packets of a byte stream as CSV",
                       "FILE.bin [--out FILE.csv]");
  options.positional("FILE.bin", "bytes read from the VN-100's serial port")
      .value("out", "FILE.csv", "write the CSV here (default: standard output)")
      .epilog(
          "One row per packet with a good CRC (common group; the sensor's units, body frame FRD); a field the\n"
          "packet does not carry is an empty cell. A summary (packets, bad CRC, unsupported, garbage bytes)\n"
          "goes to stderr as JSON.");
  if (const int rc = parse(options, argc, argv); rc >= 0) return rc;
  std::vector<std::uint8_t> bytes;
  if (!read_file(options, options.positionals()[0], bytes)) return 1;
  std::ofstream file;
  std::ostream* out = &std::cout;
  if (options.has("out")) {
    file.open(options.get("out"));
    if (!file) {
      options.error(options.get("out") + ": cannot create");
      return 1;
    }
    out = &file;
  }
  const auto s = wire::write_vn100_csv(bytes, *out);
  out->flush();
  ordered_json summary = {{"file", options.positionals()[0]},
                          {"packets", s.packets},
                          {"bad_crc", s.bad_crc},
                          {"unsupported", s.unsupported},
                          {"bad_header", s.bad_header},
                          {"ascii_lines", s.ascii_lines},
                          {"ascii_bad_checksum", s.ascii_bad_checksum},
                          {"garbage_bytes", s.garbage_bytes}};
  std::cerr << summary.dump() << std::endl;
  return 0;
}

// ---- dispatch ------------------------------------------------------------------------------------------

struct Command {
  const char* group;
  const char* name;
  const char* summary;
  int (*run)(int, const char* const*);
};

constexpr Command kCommands[] = {
    {"ouster", "decode", "pcap → per frame PLY + range / near-IR PNG, JSON summary", &ouster_decode},
    {"ouster", "record", "UDP port(s) → pcap", &ouster_record},
    {"ouster", "replay", "pcap → UDP, original timing scaled by --rate", &ouster_replay},
    {"ouster", "map", "pcap → voxel map → OctoMap .bt", &ouster_map},
    {"mavlink", "decode", ".tlog / raw stream → one JSON object per frame", &mavlink_decode},
    {"mavlink", "encode", "NAME + JSON fields → frame as hex", &mavlink_encode},
    {"dronecan", "decode", "candump -L log → one JSON object per transfer", &dronecan_decode},
    {"vn100", "decode", "byte stream → CSV of the samples", &vn100_decode},
};

int help(const char* group) {
  std::cout << "ballast-wire — record, decode and replay what crosses the wires (Ouster, MAVLink, DroneCAN, VN-100)\n\n"
            << "Usage: ballast-wire " << (group ? group : "GROUP") << " COMMAND [options]\n\nCommands:\n";
  for (const Command& c : kCommands) {
    if (group != nullptr && std::string(group) != c.group) continue;
    std::printf("  %-8s %-7s %s\n", c.group, c.name, c.summary);
  }
  std::cout << "\nEvery command answers --help. Exit status: 0 done, 1 unusable input, 2 bad command line.\n"
            << "Guide: docs/wire-tools.md\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  auto refuse = [](const std::string& message) {
    std::cerr << "ballast-wire: " << message << " (try --help)\n";
    return 2;
  };
  if (argc < 2) return refuse("missing GROUP (ouster, mavlink, dronecan, vn100)");
  const std::string group = argv[1];
  if (group == "--help" || group == "-h") return help(nullptr);
  bool known_group = false;
  for (const Command& c : kCommands) known_group = known_group || group == c.group;
  if (!known_group) {
    return refuse(group.rfind("-", 0) == 0 ? "unknown option '" + group + "'"
                                           : "unknown group '" + group + "' (ouster, mavlink, dronecan, vn100)");
  }
  if (argc < 3) return refuse("missing COMMAND after '" + group + "'");
  const std::string command = argv[2];
  if (command == "--help" || command == "-h") return help(argv[1]);
  for (const Command& c : kCommands) {
    if (group == c.group && command == c.name) {
      return c.run(argc - 2, argv + 2);
    }
  }
  return refuse("unknown command '" + group + " " + command + "'");
}
