// The flight program's configuration: the installed default is valid, and every kind of mistake is
// refused with file:line:col, the key and the reason — all of them in one pass.
#include "fc/flight_config.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "support/paths.hpp"

namespace ballast::fc {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// A small valid configuration; tests replace one line to break it.
std::string base_config() {
  return R"(data_dir: /tmp/ballast
cores: {big_cpus: "1", little_cpus: "0"}
realtime: {base_period_us: 2500}
lidar:
  metadata_file: /etc/ballast/ouster-metadata.json
  lidar_port: 0
imu:
  enabled: true
  device: /dev/pts/9
  baud: 921600
autopilot:
  link: udp
  udp: {bind_address: 127.0.0.1, port: 0, remote_address: 127.0.0.1, remote_port: 14580}
  request_offboard: true
map:
  resolution_m: 0.1
  bounds_min_m: [-4, -4, -1]
  bounds_max_m: [4, 4, 3]
tasks:
  - {name: lidar,     rate_hz: 200, core: little, priority: 20, budget_us: 2000}
  - {name: imu,       rate_hz: 400, core: little, priority: 21, budget_us: 500}
  - {name: autopilot, rate_hz: 100, core: little, priority: 19, budget_us: 1000}
  - {name: guidance,  rate_hz: 50,  core: big,    priority: 18, budget_us: 2000}
  - {name: mapping,   rate_hz: 20,  core: big,    priority: 10, budget_us: 40000}
  - {name: health,    rate_hz: 10,  core: little, priority: 5,  budget_us: 500}
  - {name: logger,    rate_hz: 1,   core: little, priority: 2,  budget_us: 500000, max_periods: 5}
)";
}

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

Result<FlightConfig> parse(const std::string& text) {
  auto document = config::Document::parse(text, "fc.yaml");
  EXPECT_TRUE(document.ok());
  return parse_flight_config(*document);
}

TEST(FlightConfig, InstalledDefaultIsValidAndSchedulesEveryEnabledTask) {
  const auto path = test::source_dir() / "toolchain" / "deploy" / "ballast-fc.yaml";
  auto c = load_flight_config(path.string());
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->data_dir, "/var/lib/ballast");
  EXPECT_EQ(c->autopilot.link, AutopilotLink::serial);
  EXPECT_FALSE(c->autopilot.request_offboard) << "the shipped configuration must not arm the vehicle on boot";
  EXPECT_TRUE(c->imu.enabled);
  EXPECT_FALSE(c->dronecan.enabled);
  ASSERT_EQ(c->tasks.size(), kTaskCount);
  for (const TaskRow& t : c->tasks) EXPECT_EQ(t.enabled, t.id != TaskId::dronecan) << to_string(t.id);
  const TaskRow* mapping = c->task(TaskId::mapping);
  ASSERT_NE(mapping, nullptr);
  EXPECT_EQ(mapping->core_class, rt::CoreClass::big);
  EXPECT_EQ(c->task(TaskId::lidar)->core_class, rt::CoreClass::little);
  EXPECT_DOUBLE_EQ(c->map.resolution_m, 0.05);
  EXPECT_EQ(c->realtime.base_period_ns, 2'500 * kNsPerUs);
  // Corners on arcs, as the mission flies them (autonomy::MissionConfig::corner_blend_m / _tolerance_m).
  EXPECT_DOUBLE_EQ(c->guidance.corner_blend_m, 0.3);
  EXPECT_DOUBLE_EQ(c->guidance.corner_blend_tolerance_m, 0.04);
}

TEST(FlightConfig, ReadsTheGuidanceCrossTrackGainAndStopBraking) {
  auto c = parse(base_config() +
                 "guidance:\n  max_accel_mps2: 2.0\n  cross_track_gain_per_s: 2.0\n  stop_accel_mps2: 1.0\n");
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_DOUBLE_EQ(c->guidance.max_accel_mps2, 2.0);
  EXPECT_DOUBLE_EQ(c->guidance.cross_track_gain_per_s, 2.0);
  EXPECT_DOUBLE_EQ(c->guidance.stop_accel_mps2, 1.0);
  auto off = parse(base_config() + "guidance:\n  nominal_speed_mps: 1.0\n");
  ASSERT_TRUE(off.ok()) << off.error().message;
  EXPECT_DOUBLE_EQ(off->guidance.cross_track_gain_per_s, 0.0);  // off unless asked for
  EXPECT_DOUBLE_EQ(off->guidance.stop_accel_mps2, 0.0);
  auto bad = parse(base_config() + "guidance:\n  stop_accel_mps2: -1\n");
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.error().message, HasSubstr("guidance.stop_accel_mps2"));
}

TEST(FlightConfig, ReadsTheUdpAutopilotAndTheMount) {
  auto c = parse(replace(base_config(), "  lidar_port: 0\n",
                         "  lidar_port: 0\n  body_to_lidar: {translation_m: [0.1, 0, 0.2], rpy_deg: [0, 0, 90]}\n"));
  ASSERT_TRUE(c.ok()) << c.error().message;
  EXPECT_EQ(c->autopilot.link, AutopilotLink::udp);
  EXPECT_EQ(c->autopilot.udp_remote_port, 14580);
  EXPECT_TRUE(c->autopilot.request_offboard);
  ASSERT_TRUE(c->lidar.lidar_port.has_value());
  EXPECT_EQ(*c->lidar.lidar_port, 0);
  const Eigen::Vector3d x_lidar_in_body = c->lidar.body_to_lidar.orientation * Eigen::Vector3d::UnitX();
  EXPECT_NEAR((x_lidar_in_body - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12) << "yaw 90° turns x onto y";
  EXPECT_NEAR((c->lidar.body_to_lidar.position - Eigen::Vector3d(0.1, 0, 0.2)).norm(), 0.0, 1e-12);
}

TEST(FlightConfig, ErrorNamesFileLineColumnKeyAndReason) {
  auto c = parse(replace(base_config(), "resolution_m: 0.1", "resolution_m: 0"));
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr("fc.yaml:16:17: map.resolution_m: must be in [0.01, 1]"));
}

TEST(FlightConfig, ReportsEveryProblemOfTheFileInOnePass) {
  std::string text = replace(base_config(), "resolution_m: 0.1", "resolution_m: 7");
  text = replace(text, "baud: 921600", "baud: 1234567");
  text = replace(text, "data_dir: /tmp/ballast", "data_dir: /tmp/ballast\nsnapshot_every: 3");
  auto c = parse(text);
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr("map.resolution_m"));
  EXPECT_THAT(c.error().message, HasSubstr("imu.baud"));
  EXPECT_THAT(c.error().message, HasSubstr("snapshot_every"));
}

TEST(FlightConfig, RejectsAnUnknownTaskName) {
  auto c = parse(replace(base_config(), "{name: health,", "{name: healht,"));
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr("tasks[5].name: unknown task 'healht'"));
  EXPECT_THAT(c.error().message, HasSubstr("no row for task 'health'"));
}

TEST(FlightConfig, RejectsARateThatDoesNotDivideTheBaseTickAtItsRow) {
  auto c = parse(replace(base_config(), "{name: guidance,  rate_hz: 50,", "{name: guidance,  rate_hz: 30,"));
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr("fc.yaml:23:"));
  EXPECT_THAT(c.error().message, HasSubstr("tasks[3].rate_hz: task 'guidance': 30 Hz is not the 400 Hz base tick"));
}

TEST(FlightConfig, RejectsATaskListedTwice) {
  auto c = parse(replace(base_config(), "{name: health,", "{name: mapping,"));
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr("task 'mapping' is listed twice (also tasks[4])"));
}

TEST(FlightConfig, NeedsARowForEveryEnabledDeviceButNotForDisabledOnes) {
  // Without the imu row, an enabled VN-100 is an error ...
  const std::string without_imu =
      replace(base_config(), "  - {name: imu,       rate_hz: 400, core: little, priority: 21, budget_us: 500}\n", "");
  auto c = parse(without_imu);
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr("no row for task 'imu'"));
  // ... and fine once the IMU is disabled; dronecan (disabled by default) never needed one.
  auto d =
      parse(replace(without_imu, "  enabled: true\n  device: /dev/pts/9", "  enabled: false\n  device: /dev/pts/9"));
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(d->task(TaskId::imu), nullptr);
  EXPECT_EQ(d->task(TaskId::dronecan), nullptr);
}

TEST(FlightConfig, RowOfADisabledDeviceIsKeptButNotScheduled) {
  auto c = parse(replace(base_config(), "  enabled: true\n  device: /dev/pts/9", "  enabled: false"));
  ASSERT_TRUE(c.ok()) << c.error().message;
  ASSERT_NE(c->task(TaskId::imu), nullptr);
  EXPECT_FALSE(c->task(TaskId::imu)->enabled);
}

TEST(FlightConfig, RemoteAddressNeedsARemotePort) {
  auto c = parse(replace(base_config(), ", remote_port: 14580", ""));
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr("autopilot.udp.remote_port: remote_address is set"));
}

TEST(FlightConfig, SerialLinkNeedsItsDevice) {
  auto c = parse(replace(base_config(), "link: udp", "link: serial"));
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr("autopilot.serial: link is serial"));
}

TEST(FlightConfig, DroneCanNeedsExactlyOneTransport) {
  auto c = parse(replace(base_config(), "map:\n", "dronecan: {enabled: true}\nmap:\n"));
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr("dronecan: enabled: give exactly one of interface"));
}

TEST(FlightConfig, InvertedMapBoundsAreRefused) {
  auto c = parse(replace(base_config(), "bounds_max_m: [4, 4, 3]", "bounds_max_m: [4, -5, 3]"));
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr("map.bounds_max_m: must be greater than bounds_min_m"));
}

TEST(FlightConfig, HalfGivenCoreListsAreRefused) {
  auto c = parse(replace(base_config(), R"(cores: {big_cpus: "1", little_cpus: "0"})", R"(cores: {big_cpus: "1"})"));
  ASSERT_FALSE(c.ok());
  EXPECT_THAT(c.error().message, HasSubstr("give both big_cpus and little_cpus"));
}

TEST(PathFile, ReadsWaypointsWithTheirYawModes) {
  auto document = config::Document::parse(R"(waypoints:
  - {position_enu_m: [0, 0, 1]}
  - {position_enu_m: [1, 0, 1], yaw_rad: 1.5, stop: true, dwell_s: 2}
  - {position_enu_m: [1, 1, 1], max_speed_mps: 0.3}
)",
                                          "path.yaml");
  ASSERT_TRUE(document.ok());
  auto path = parse_path(*document);
  ASSERT_TRUE(path.ok()) << path.error().message;
  ASSERT_EQ(path->size(), 3U);
  EXPECT_EQ((*path)[0].yaw_mode, mission::YawMode::kAlongPath);
  EXPECT_EQ((*path)[1].yaw_mode, mission::YawMode::kFixed) << "a yaw given means a fixed yaw";
  EXPECT_DOUBLE_EQ((*path)[1].yaw_rad, 1.5);
  EXPECT_TRUE((*path)[1].stop);
  EXPECT_DOUBLE_EQ((*path)[1].dwell_s, 2.0);
  EXPECT_DOUBLE_EQ((*path)[2].max_speed_mps, 0.3);
}

TEST(PathFile, RefusesAMalformedWaypointNamingItsLine) {
  auto document = config::Document::parse("waypoints:\n  - {position_enu_m: [0, 0, 1]}\n  - {position_enu_m: [1, 0]}\n",
                                          "path.yaml");
  ASSERT_TRUE(document.ok());
  auto path = parse_path(*document);
  ASSERT_FALSE(path.ok());
  EXPECT_THAT(path.error().message, HasSubstr("path.yaml:3:"));
  EXPECT_THAT(path.error().message, HasSubstr("waypoints[1].position_enu_m: expected 3 numbers"));
}

TEST(PathFile, RefusesAnEmptyPath) {
  auto document = config::Document::parse("waypoints: []\n", "path.yaml");
  ASSERT_TRUE(document.ok());
  auto path = parse_path(*document);
  ASSERT_FALSE(path.ok());
  EXPECT_THAT(path.error().message, HasSubstr("no waypoints"));
}

}  // namespace
}  // namespace ballast::fc
