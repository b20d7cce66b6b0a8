#pragma once
// The wire side of a bench for ballast-fc, in the test process: a PX4-like autopilot on UDP
// (hil::Px4Emulator), a VN-100 on the master end of a pty (hil::Vn100Emulator) and an OS0-64 sending
// LEGACY lidar packets (drivers/ouster PacketWriter) of a box-shaped room around the vehicle, with the
// real metadata of the OS0-64 flown in the tank trials. The vehicle tracks the autopilot's last setpoint
// perfectly, position and yaw (what a PX4 position controller does on a bench, without its dynamics).
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/frames.hpp"
#include "drivers/autopilot/byte_link.hpp"
#include "drivers/io/pty.hpp"
#include "drivers/io/serial_port.hpp"
#include "drivers/io/udp_socket.hpp"
#include "drivers/ouster/ouster_metadata.hpp"
#include "drivers/ouster/ouster_packet_writer.hpp"
#include "drivers/ouster/xyz_lut.hpp"
#include "drivers/vn100/vn100_protocol.hpp"
#include "hil/px4_emulator.hpp"
#include "hil/vn100_emulator.hpp"
#include "support/paths.hpp"

namespace ballast::fc::test_rig {

namespace ouster = drivers::ouster;

/// The room the LiDAR sees, world frame ENU (m).
inline const Eigen::Vector3d kRoomMin(-3.0, -2.5, -0.5);
inline const Eigen::Vector3d kRoomMax(3.0, 2.5, 2.5);
/// Where the vehicle starts (ENU): hovering 1 m up at the origin.
inline const Eigen::Vector3d kStartEnu(0.0, 0.0, 1.0);
/// The vehicle starts facing north: ENU yaw π/2 (body x along world y).
inline const double kYawEnuRad = std::numbers::pi / 2;

inline std::filesystem::path metadata_path() { return test::shared_data_dir() / "ouster" / "rmf_os0_64.json"; }

struct Bench {
  std::unique_ptr<hil::Vn100Emulator> vn100;
  std::string vn100_device;  ///< the pty slave ballast-fc opens
  std::optional<drivers::autopilot::UdpByteLink> px4_link;
  std::unique_ptr<hil::Px4Emulator> px4;
  std::optional<drivers::io::UdpSocket> lidar_sender;
  ouster::SensorInfo sensor;
  std::unique_ptr<ouster::PacketWriter> writer;
  std::unique_ptr<ouster::XyzLut> lut;
  LidarScan frame;  // the frame being sent
  std::vector<std::uint8_t> packet;
  std::vector<Eigen::Vector3f> directions, offsets;  // per pixel, sensor frame
  std::optional<sockaddr_in> lidar_destination;
  TimeNs next_packet_ns = 0;
  std::size_t next_column = 0;
  std::uint32_t frame_id = 0;
  std::uint64_t frames_sent = 0;
  Eigen::Vector3d position_enu = kStartEnu;
  double yaw_enu_rad = kYawEnuRad;
  double yaw_rate_up_radps = 0.0;
  TimeNs last_track_ns = 0;

  void open() {
    auto pty = drivers::io::open_pty();
    ASSERT_TRUE(pty.ok()) << pty.error().message;
    auto master = drivers::io::SerialPort::adopt(std::move(pty->master), "vn100-master", 921600);
    ASSERT_TRUE(master.ok()) << master.error().message;
    vn100 = std::make_unique<hil::Vn100Emulator>(std::move(master.value()));
    // Keep the slave open here too: a pty whose slave side was never opened reads EIO on the master.
    vn100_slave_keepalive = std::move(pty->slave);
    vn100_device = pty->slave_name;

    auto link = drivers::autopilot::UdpByteLink::open("127.0.0.1", 0);  // answers whoever talks to it
    ASSERT_TRUE(link.ok()) << link.error().message;
    px4_link.emplace(std::move(link.value()));
    px4 = std::make_unique<hil::Px4Emulator>(hil::Px4EmulatorConfig{}, *px4_link);
    set_vehicle();

    auto sender = drivers::io::UdpSocket::open({"127.0.0.1", 0, 1 << 20, 1, 64});
    ASSERT_TRUE(sender.ok()) << sender.error().message;
    lidar_sender.emplace(std::move(sender.value()));
    auto info = ouster::load_metadata(metadata_path());
    ASSERT_TRUE(info.ok()) << info.error().message;
    sensor = info.value();
    writer = std::make_unique<ouster::PacketWriter>(sensor);
    lut = std::make_unique<ouster::XyzLut>(sensor);
    frame.reset(sensor.beams, sensor.columns_per_frame);
    packet.resize(writer->layout().packet_bytes);
    directions.resize(frame.size());
    offsets.resize(frame.size());
    for (std::size_t r = 0; r < sensor.beams; ++r) {
      for (std::size_t m = 0; m < sensor.columns_per_frame; ++m) {
        const std::size_t i = frame.index(r, m);
        offsets[i] = lut->point(r, m, 0);
        directions[i] = lut->point(r, m, 1000) - offsets[i];  // the LUT is linear in range
      }
    }
  }

  [[nodiscard]] std::uint16_t px4_port() const { return px4_link->local_port(); }

  void set_lidar_port(std::uint16_t port) {
    auto d = drivers::io::ipv4_address("127.0.0.1", port);
    ASSERT_TRUE(d.ok());
    lidar_destination = *d;
  }

  // The vehicle (ENU position and yaw) as the autopilot reports it, in NED/FRD.
  void set_vehicle() {
    hil::Px4VehicleNed v;
    v.position_ned_m = {position_enu.y(), position_enu.x(), -position_enu.z()};
    // NED yaw is measured from north, clockwise: yaw_ned = π/2 − yaw_enu.
    v.orientation_ned_frd = Eigen::AngleAxisd(std::numbers::pi / 2 - yaw_enu_rad, Eigen::Vector3d::UnitZ());
    v.landed = false;
    px4->set_vehicle(v);
  }

  // Perfect tracking: the vehicle is where the last setpoint puts it, with its yaw, and the IMU feels
  // the yaw rate that takes.
  void track_setpoint(TimeNs now_ns) {
    if (px4->offboard() && px4->last_setpoint()) {
      const auto& sp = *px4->last_setpoint();
      position_enu = {sp.y, sp.x, -sp.z};
      const double yaw = std::numbers::pi / 2 - static_cast<double>(sp.yaw);
      if (last_track_ns > 0 && now_ns > last_track_ns) {
        const double dyaw = std::remainder(yaw - yaw_enu_rad, 2 * std::numbers::pi);
        yaw_rate_up_radps = dyaw / (1e-9 * static_cast<double>(now_ns - last_track_ns));
      }
      yaw_enu_rad = yaw;
    }
    last_track_ns = now_ns;
    set_vehicle();
  }

  // Fills the columns [first, first + count) with the room as seen from the current pose (range per
  // pixel along its beam), stamped on the sensor's own clock.
  void render_columns(std::size_t first, std::size_t count, TimeNs sensor_time_ns) {
    const Eigen::Matrix3f r_world_sensor =
        Eigen::AngleAxisd(yaw_enu_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix().cast<float>();
    const Eigen::Vector3f p = position_enu.cast<float>();
    const Eigen::Vector3f lo = kRoomMin.cast<float>();
    const Eigen::Vector3f hi = kRoomMax.cast<float>();
    const TimeNs column_ns = kNsPerS / sensor.frequency_hz / sensor.columns_per_frame;
    for (std::size_t c = first; c < first + count; ++c) {
      for (std::size_t r = 0; r < sensor.beams; ++r) {
        const std::size_t i = frame.index(r, c);
        const Eigen::Vector3f o = p + r_world_sensor * offsets[i];
        const Eigen::Vector3f d = r_world_sensor * directions[i];
        float t = 1e9F;
        for (int a = 0; a < 3; ++a) {
          if (d[a] > 1e-6F) t = std::min(t, (hi[a] - o[a]) / d[a]);
          if (d[a] < -1e-6F) t = std::min(t, (lo[a] - o[a]) / d[a]);
        }
        frame.range_mm[i] = static_cast<std::uint32_t>(std::max(0.0F, t) * 1000.0F);
      }
      frame.column_stamp_ns[c] = sensor_time_ns + static_cast<TimeNs>(c - first) * column_ns;
      frame.column_valid[c] = 1;
    }
    frame.frame_id = frame_id;
  }

  // Sends every lidar packet due by `now_ns` (the sensor's packet rate); returns packets sent.
  std::size_t send_lidar_due(TimeNs now_ns) {
    if (!lidar_destination) return 0;
    if (next_packet_ns == 0) next_packet_ns = now_ns;
    std::size_t sent = 0;
    while (next_packet_ns <= now_ns && sent < 64) {
      render_columns(next_column, sensor.columns_per_packet, next_packet_ns + 5'000 * kNsPerS);  // sensor clock
      const std::size_t n =
          writer->write_lidar_packet(frame, static_cast<std::uint16_t>(next_column), std::span(packet));
      if (n > 0 && lidar_sender->send_to(std::span(packet.data(), n), *lidar_destination)) ++sent;
      next_column += sensor.columns_per_packet;
      if (next_column >= sensor.columns_per_frame) {
        next_column = 0;
        ++frame_id;
        ++frames_sent;
      }
      next_packet_ns += writer->packet_period_ns();
    }
    return sent;
  }

  // The VN-100: gravity and the vehicle's yaw rate (FRD: z down, so a left turn is negative).
  [[nodiscard]] drivers::vn100::Vn100Measurement imu_measurement(TimeNs now_ns) const {
    drivers::vn100::Vn100Measurement m;
    m.fields = drivers::vn100::kTimeStartup | drivers::vn100::kQuaternion | drivers::vn100::kAngularRate |
               drivers::vn100::kAccel;
    m.time_startup_ns = static_cast<std::uint64_t>(now_ns);
    m.angular_rate_frd_radps = {0.0F, 0.0F, static_cast<float>(-yaw_rate_up_radps)};
    m.accel_frd_mps2 = {0.0F, 0.0F, -9.81F};
    return m;
  }

  /// One step of every device at `now_ns`. True when the VN-100 wrote a packet.
  bool step(TimeNs now_ns) {
    vn100->service_commands();
    const bool imu_written = vn100->step(now_ns, imu_measurement(now_ns));
    track_setpoint(now_ns);
    px4->step(now_ns);
    (void)send_lidar_due(now_ns);
    return imu_written;
  }

  drivers::io::UniqueFd vn100_slave_keepalive;
};

struct ConfigOptions {
  std::string data_dir;
  std::string vn100_device;
  std::uint16_t px4_port = 0;
  double snapshot_period_s = 1.0;
  std::string extra;  ///< appended at the top level (e.g. path_file)
};

/// A ballast-fc configuration for the bench: every device on loopback, low priorities (a shared CI
/// machine), the cores listed when there are two (an x86 host has no MIDR), a 10 × 10 × 5 m map.
inline std::string config_text(const ConfigOptions& o) {
  const bool two_cores = std::thread::hardware_concurrency() >= 2;
  std::string text = "data_dir: " + o.data_dir + "\n";
  if (two_cores) text += "cores: {big_cpus: \"1\", little_cpus: \"0\"}\n";
  text += "realtime: {base_period_us: 2500, lock_memory: true}\n";
  text += "lidar:\n  metadata_file: " + metadata_path().string() +
          "\n  bind_address: 127.0.0.1\n  lidar_port: 0\n  silence_timeout_s: 2.0\n";
  text += "imu:\n  enabled: true\n  device: " + o.vn100_device +
          "\n  baud: 921600\n  rate_divisor: 4\n  configure_timeout_s: 0.5\n  silence_timeout_s: 2.0\n";
  text +=
      "autopilot:\n  link: udp\n  udp: {bind_address: 127.0.0.1, port: 0, remote_address: 127.0.0.1, remote_port: " +
      std::to_string(o.px4_port) + "}\n  request_offboard: true\n  offboard_warmup_s: 1.0\n";
  char map[256];
  std::snprintf(map, sizeof(map),
                "map:\n  resolution_m: 0.1\n  bounds_min_m: [-3.5, -3.0, -1.0]\n  bounds_max_m: [3.5, 3.0, 3.0]\n"
                "  max_range_m: 15\n  min_range_m: 0.2\n  snapshot_period_s: %g\n",
                o.snapshot_period_s);
  text += map;
  text += "guidance: {nominal_speed_mps: 1.0}\n";
  text += o.extra;
  text += R"(tasks:
  - {name: lidar,     rate_hz: 200, core: little, priority: 8, budget_us: 2000}
  - {name: imu,       rate_hz: 400, core: little, priority: 9, budget_us: 1000}
  - {name: autopilot, rate_hz: 100, core: little, priority: 7, budget_us: 2000}
  - {name: guidance,  rate_hz: 50,  core: big,    priority: 6, budget_us: 2000}
  - {name: mapping,   rate_hz: 20,  core: big,    priority: 4, budget_us: 40000}
  - {name: health,    rate_hz: 10,  core: little, priority: 3, budget_us: 1000}
  - {name: logger,    rate_hz: 1,   core: little, priority: 1, budget_us: 900000, max_periods: 5}
)";
  return text;
}

/// A short path from the start: 1 m east, then 1 m north, stopping at the end.
inline const char* kPathText = R"(waypoints:
  - {position_enu_m: [0.0, 0.0, 1.0]}
  - {position_enu_m: [1.0, 0.0, 1.0]}
  - {position_enu_m: [1.0, 1.0, 1.0], stop: true}
)";

}  // namespace ballast::fc::test_rig
