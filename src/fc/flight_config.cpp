#include "fc/flight_config.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "drivers/io/serial_port.hpp"
#include "rt/rate_group.hpp"

namespace ballast::fc {
namespace {

using config::Range;
using config::Section;

constexpr double kDegToRad = std::numbers::pi / 180.0;

TimeNs seconds_to_ns(double seconds) { return static_cast<TimeNs>(std::llround(seconds * 1e9)); }

// A mount: translation in metres and roll/pitch/yaw in degrees (rotation = yaw_z · pitch_y · roll_x).
Pose read_mount(Section& s) {
  const Eigen::Vector3d t = s.optional_vec3("translation_m", Eigen::Vector3d::Zero(), Range{-5.0, 5.0});
  const Eigen::Vector3d rpy = s.optional_vec3("rpy_deg", Eigen::Vector3d::Zero(), Range{-360.0, 360.0});
  Pose pose;
  pose.position = t;
  pose.orientation = Eigen::AngleAxisd(rpy.z() * kDegToRad, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(rpy.y() * kDegToRad, Eigen::Vector3d::UnitY()) *
                     Eigen::AngleAxisd(rpy.x() * kDegToRad, Eigen::Vector3d::UnitX());
  return pose;
}

std::uint16_t read_port(Section& s, std::string_view key, std::uint16_t default_port) {
  return static_cast<std::uint16_t>(s.optional<int>(key, default_port, Range{0, 65535}));
}

std::uint32_t read_baud(Section& s, std::string_view key, std::uint32_t default_baud) {
  const auto baud = static_cast<std::uint32_t>(s.optional<std::int64_t>(key, default_baud, Range{9600, 921600}));
  if (s.has(key) && !drivers::io::is_supported_baud(baud)) {
    s.fail(key, "is not a termios baud rate (9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600)");
  }
  return baud;
}

rt::CoreClass core_class_of(const std::string& name) {
  if (name == "big") return rt::CoreClass::big;
  if (name == "little") return rt::CoreClass::little;
  return rt::CoreClass::any;
}

void read_tasks(Section& root, FlightConfig& c) {
  std::vector<Section> rows = root.sequence("tasks");
  std::array<int, kTaskCount> seen{};
  seen.fill(-1);
  struct NoTask {
    void run(TimeNs /*now*/) {}
  } no_task;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    Section& row = rows[i];
    const std::string name = row.required<std::string>("name");
    const auto known = std::find(kTaskNames.begin(), kTaskNames.end(), name);
    if (!name.empty() && known == kTaskNames.end()) {
      std::string list;
      for (auto n : kTaskNames) list += (list.empty() ? "" : ", ") + std::string(n);
      row.fail("name", "unknown task '" + name + "' (the flight program runs " + list + ")");
    }
    TaskRow t;
    t.rate_hz = row.required<double>("rate_hz", Range{0.001, 10'000.0});
    t.core_class = core_class_of(row.required_choice("core", {"big", "little", "any"}));
    t.priority = row.required<int>("priority", Range{1, 99});
    t.budget_us = row.required<std::int64_t>("budget_us", Range{1, 10'000'000});
    t.max_periods = static_cast<std::uint32_t>(row.optional<int>("max_periods", 1, Range{1, 1000}));
    if (known == kTaskNames.end()) continue;
    t.id = static_cast<TaskId>(known - kTaskNames.begin());
    const auto index = static_cast<std::size_t>(t.id);
    if (seen[index] >= 0) {
      row.fail("name", "task '" + name + "' is listed twice (also tasks[" + std::to_string(seen[index]) + "])");
      continue;
    }
    seen[index] = static_cast<int>(i);
    // The row on its own: a rate that does not divide the base tick is reported at this row.
    const rt::TaskSpec spec{kTaskNames[index], no_task,      rt::Rate::hz(t.rate_hz), t.core_class, t.priority,
                            t.budget_us,       t.max_periods};
    if (auto plan = rt::plan_rate_groups(std::span(&spec, 1), c.realtime.base_period_ns); !plan) {
      row.fail("rate_hz", plan.error().message);
    }
    c.tasks.push_back(t);
  }
  // Every task the configured devices need has a row; rows of disabled devices are kept but not run.
  for (std::size_t k = 0; k < kTaskCount; ++k) {
    const auto id = static_cast<TaskId>(k);
    const bool needed = !((id == TaskId::imu && !c.imu.enabled) || (id == TaskId::dronecan && !c.dronecan.enabled));
    if (seen[k] < 0 && needed && !rows.empty()) {
      root.fail("tasks", "no row for task '" + std::string(kTaskNames[k]) + "'");
    }
    for (TaskRow& t : c.tasks) {
      if (t.id == id) t.enabled = needed;
    }
  }
}

}  // namespace

const TaskRow* FlightConfig::task(TaskId id) const {
  for (const TaskRow& t : tasks) {
    if (t.id == id) return &t;
  }
  return nullptr;
}

Result<FlightConfig> parse_flight_config(const config::Document& document) {
  config::Reader reader(document);
  Section& root = reader.root();
  FlightConfig c;
  c.source = document.name();
  c.data_dir = root.required<std::string>("data_dir");

  if (auto cores = root.optional_section("cores")) {
    c.cores.big_cpus = cores->optional<std::string>("big_cpus", "");
    c.cores.little_cpus = cores->optional<std::string>("little_cpus", "");
    if (c.cores.big_cpus.empty() != c.cores.little_cpus.empty()) {
      cores->fail("", "give both big_cpus and little_cpus, or neither (then the MIDR of each core decides)");
    }
  }

  if (auto rt_section = root.optional_section("realtime")) {
    c.realtime.base_period_ns =
        rt_section->optional<std::int64_t>("base_period_us", 2'500, Range{100, 1'000'000}) * kNsPerUs;
    c.realtime.lock_memory = rt_section->optional<bool>("lock_memory", true);
    c.realtime.thread_stack_bytes =
        static_cast<std::size_t>(rt_section->optional<std::int64_t>("thread_stack_kib", 512, Range{64, 65'536})) * 1024;
    c.realtime.prefault_stack_bytes =
        static_cast<std::size_t>(rt_section->optional<std::int64_t>("prefault_stack_kib", 128, Range{0, 65'536})) *
        1024;
    if (c.realtime.prefault_stack_bytes >= c.realtime.thread_stack_bytes) {
      rt_section->fail("prefault_stack_kib", "must be smaller than thread_stack_kib");
    }
  }

  {
    Section lidar = root.section("lidar");
    c.lidar.metadata_file = lidar.required<std::string>("metadata_file");
    c.lidar.bind_address = lidar.optional<std::string>("bind_address", "0.0.0.0");
    if (lidar.has("lidar_port")) c.lidar.lidar_port = read_port(lidar, "lidar_port", 7502);
    if (lidar.has("imu_port")) c.lidar.imu_port = read_port(lidar, "imu_port", 7503);
    c.lidar.receive_imu = lidar.optional<bool>("receive_imu", false);
    if (auto mount = lidar.optional_section("body_to_lidar")) c.lidar.body_to_lidar = read_mount(*mount);
    c.lidar.silence_timeout_ns = seconds_to_ns(lidar.optional<double>("silence_timeout_s", 0.5, Range{0.05, 60.0}));
  }

  if (auto imu = root.optional_section("imu")) {
    c.imu.enabled = imu->optional<bool>("enabled", true);
    c.imu.device = c.imu.enabled ? imu->required<std::string>("device") : imu->optional<std::string>("device", "");
    c.imu.baud = read_baud(*imu, "baud", 921'600);
    // VN-100 UM001 register 75: RateDivisor of the 800 Hz IMU rate.
    c.imu.rate_divisor = static_cast<std::uint16_t>(imu->optional<int>("rate_divisor", 4, Range{1, 800}));
    c.imu.configure_timeout_ns = seconds_to_ns(imu->optional<double>("configure_timeout_s", 0.2, Range{0.01, 10.0}));
    c.imu.silence_timeout_ns = seconds_to_ns(imu->optional<double>("silence_timeout_s", 0.1, Range{0.005, 60.0}));
  } else {
    c.imu.enabled = false;
  }

  {
    Section ap = root.section("autopilot");
    const std::string link = ap.required_choice("link", {"serial", "udp"});
    c.autopilot.link = link == "udp" ? AutopilotLink::udp : AutopilotLink::serial;
    auto serial = ap.optional_section("serial");
    auto udp = ap.optional_section("udp");
    if (c.autopilot.link == AutopilotLink::serial && !serial) ap.fail("serial", "link is serial: give serial.device");
    if (c.autopilot.link == AutopilotLink::udp && !udp) ap.fail("udp", "link is udp: give udp.port");
    if (serial) {
      c.autopilot.serial_device = c.autopilot.link == AutopilotLink::serial
                                      ? serial->required<std::string>("device")
                                      : serial->optional<std::string>("device", "");
      c.autopilot.serial_baud = read_baud(*serial, "baud", 921'600);
    }
    if (udp) {
      c.autopilot.udp_bind_address = udp->optional<std::string>("bind_address", "0.0.0.0");
      c.autopilot.udp_port = read_port(*udp, "port", 14540);
      c.autopilot.udp_remote_address = udp->optional<std::string>("remote_address", "");
      c.autopilot.udp_remote_port = read_port(*udp, "remote_port", 0);
      if (!c.autopilot.udp_remote_address.empty() && c.autopilot.udp_remote_port == 0) {
        udp->fail("remote_port", "remote_address is set: give remote_port too");
      }
    }
    auto& s = c.autopilot.session;
    s.system_id = static_cast<std::uint8_t>(ap.optional<int>("system_id", 1, Range{1, 255}));
    s.component_id = static_cast<std::uint8_t>(ap.optional<int>("component_id", 191, Range{1, 255}));
    s.target_system = static_cast<std::uint8_t>(ap.optional<int>("target_system", 1, Range{1, 255}));
    s.target_component = static_cast<std::uint8_t>(ap.optional<int>("target_component", 1, Range{1, 255}));
    // PX4 leaves OFFBOARD when setpoints come slower than 2 Hz (user guide "Offboard Mode").
    const double setpoint_hz = ap.optional<double>("setpoint_rate_hz", 20.0, Range{2.5, 250.0});
    s.setpoint_period_ns = static_cast<TimeNs>(1e9 / setpoint_hz);
    s.offboard_warmup_ns = seconds_to_ns(ap.optional<double>("offboard_warmup_s", 1.5, Range{1.0, 30.0}));
    s.link_timeout_ns = seconds_to_ns(ap.optional<double>("link_timeout_s", 3.0, Range{0.5, 60.0}));
    s.send_odometry = false;
    c.autopilot.request_offboard = ap.optional<bool>("request_offboard", false);
  }

  if (auto can = root.optional_section("dronecan")) {
    c.dronecan.enabled = can->optional<bool>("enabled", false);
    c.dronecan.interface = can->optional<std::string>("interface", "");
    c.dronecan.local_socket = can->optional<std::string>("local_socket", "");
    c.dronecan.node_id = static_cast<std::uint8_t>(can->optional<int>("node_id", 100, Range{1, 127}));
    if (c.dronecan.enabled && c.dronecan.interface.empty() == c.dronecan.local_socket.empty()) {
      can->fail("", "enabled: give exactly one of interface (SocketCAN, e.g. can0) or local_socket (a path)");
    }
  }

  {
    Section m = root.section("map");
    c.map.resolution_m = m.required<double>("resolution_m", Range{0.01, 1.0});
    c.map.bounds_world.min_m = m.required_vec3("bounds_min_m", Range{-1e4, 1e4});
    c.map.bounds_world.max_m = m.required_vec3("bounds_max_m", Range{-1e4, 1e4});
    c.map.margin_m = m.optional<double>("margin_m", 0.5, Range{0.0, 100.0});
    c.map.max_range_m = m.optional<double>("max_range_m", 20.0, Range{0.5, 200.0});
    c.map.min_range_m = m.optional<double>("min_range_m", 0.3, Range{0.0, 10.0});
    c.map.max_voxels =
        static_cast<std::size_t>(m.optional<std::int64_t>("max_voxels", 50'000'000, Range{1'000, 400'000'000}));
    c.snapshot_period_ns = seconds_to_ns(m.optional<double>("snapshot_period_s", 10.0, Range{0.0, 3600.0}));
    if ((c.map.bounds_world.max_m.array() <= c.map.bounds_world.min_m.array()).any()) {
      m.fail("bounds_max_m", "must be greater than bounds_min_m on every axis");
    } else if (Status s = map::validate(c.map); !s.ok()) {
      m.fail("", s.error().message);
    }
  }

  if (auto g = root.optional_section("guidance")) {
    c.guidance.nominal_speed_mps = g->optional<double>("nominal_speed_mps", 0.85, Range{0.05, 5.0});
    c.guidance.max_accel_mps2 = g->optional<double>("max_accel_mps2", 1.0, Range{0.05, 10.0});
    c.guidance.max_yaw_rate_radps = g->optional<double>("max_yaw_rate_radps", 0.8, Range{0.05, 6.0});
    c.guidance.max_lateral_accel_mps2 = g->optional<double>(
        "max_lateral_accel_mps2", mission::GuidanceConfig{}.max_lateral_accel_mps2, Range{0.0, 10.0});
    c.guidance.corner_blend_m =
        g->optional<double>("corner_blend_m", mission::GuidanceConfig{}.corner_blend_m, Range{0.0, 2.0});
    c.guidance.corner_blend_tolerance_m = g->optional<double>(
        "corner_blend_tolerance_m", mission::GuidanceConfig{}.corner_blend_tolerance_m, Range{0.001, 0.5});
    c.guidance.cross_track_gain_per_s = g->optional<double>(
        "cross_track_gain_per_s", mission::GuidanceConfig{}.cross_track_gain_per_s, Range{0.0, 10.0});
    c.guidance.stop_accel_mps2 =
        g->optional<double>("stop_accel_mps2", mission::GuidanceConfig{}.stop_accel_mps2, Range{0.0, 10.0});
    c.guidance.max_lead_m = g->optional<double>("max_lead_m", 0.6, Range{0.05, 10.0});
    c.guidance.arrival_tolerance_m = g->optional<double>("arrival_tolerance_m", 0.12, Range{0.01, 2.0});
    c.guidance.max_waypoints =
        static_cast<std::size_t>(g->optional<std::int64_t>("max_waypoints", 8192, Range{2, 1'000'000}));
    if (Status s = mission::validate(c.guidance); !s.ok()) g->fail("", s.error().message);
  } else {
    c.guidance.nominal_speed_mps = 0.85;  // the paper's field speed
  }

  c.path_file = root.optional<std::string>("path_file", "");
  read_tasks(root, c);
  root.reject_unknown_keys();
  if (!reader.ok()) return Error{reader.message()};
  return c;
}

Result<FlightConfig> load_flight_config(const std::string& path) {
  auto document = config::Document::load(path);
  if (!document) return document.error();
  return parse_flight_config(*document);
}

Result<mission::Path> parse_path(const config::Document& document) {
  config::Reader reader(document);
  mission::Path path;
  for (Section& w : reader.root().sequence("waypoints")) {
    mission::Waypoint p;
    p.position_enu_m = w.required_vec3("position_enu_m", Range{-1e4, 1e4});
    p.yaw_rad = w.optional<double>("yaw_rad", 0.0, Range{-2 * std::numbers::pi, 2 * std::numbers::pi});
    const std::string yaw =
        w.optional_choice("yaw", w.has("yaw_rad") ? "fixed" : "along_path", {"along_path", "fixed"});
    p.yaw_mode = yaw == "fixed" ? mission::YawMode::kFixed : mission::YawMode::kAlongPath;
    p.max_speed_mps = w.optional<double>("max_speed_mps", 0.0, Range{0.0, 5.0});
    p.stop = w.optional<bool>("stop", false);
    p.dwell_s = w.optional<double>("dwell_s", 0.0, Range{0.0, 600.0});
    path.push_back(p);
  }
  reader.root().reject_unknown_keys();
  if (reader.ok() && path.empty()) reader.root().fail("waypoints", "the path has no waypoints");
  if (!reader.ok()) return Error{reader.message()};
  return path;
}

Result<mission::Path> load_path_file(const std::string& path) {
  auto document = config::Document::load(path);
  if (!document) return document.error();
  return parse_path(*document);
}

}  // namespace ballast::fc
