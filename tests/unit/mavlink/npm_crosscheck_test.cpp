// Cross-check against an independent MAVLink implementation: node-mavlink (npm, installed by
// toolchain/setup into tests/tools/mavlink-js) serialises the same messages from its own definitions;
// the frames must be byte-identical to ours, and ours must parse node's.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include "drivers/autopilot/mavlink_codec.hpp"
#include "support/paths.hpp"

namespace ballast::drivers::mavlink {
namespace {

using nlohmann::json;

bool have_program(const char* name) {
  const std::string cmd = std::string("command -v ") + name + " >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

std::string hex(std::span<const std::uint8_t> bytes) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (std::uint8_t b : bytes) {
    s.push_back(digits[b >> 4]);
    s.push_back(digits[b & 0xF]);
  }
  return s;
}

struct Case {
  std::string name;
  json request;
  std::vector<std::uint8_t> ours;
};

template <class T>
Case make(const std::string& js_class, const T& m, std::uint8_t seq, json fields) {
  Case c;
  c.name = js_class;
  c.request = {{"message", js_class}, {"seq", seq}, {"sysid", 1}, {"compid", 191}, {"fields", std::move(fields)}};
  c.ours.resize(kMaxFrameBytes);
  c.ours.resize(encode(m, {seq, 1, 191}, c.ours));
  return c;
}

// Values are exactly representable in float so both sides round identically.
std::vector<Case> cases() {
  std::vector<Case> out;
  Heartbeat hb;
  hb.custom_mode = px4_custom_mode(kPx4MainModeOffboard);
  hb.type = kMavTypeOnboardController;
  hb.autopilot = kMavAutopilotInvalid;
  hb.base_mode = 0x81;
  hb.system_status = kMavStateActive;
  out.push_back(make("Heartbeat", hb, 1,
                     {{"customMode", hb.custom_mode},
                      {"type", 18},
                      {"autopilot", 8},
                      {"baseMode", 0x81},
                      {"systemStatus", 4},
                      {"mavlinkVersion", 3}}));
  SysStatus ss;
  ss.onboard_control_sensors_present = 0x0123ABCD;
  ss.onboard_control_sensors_enabled = 0x00FF00FF;
  ss.onboard_control_sensors_health = 7;
  ss.load = 500;
  ss.voltage_battery = 16200;
  ss.current_battery = -1;
  ss.drop_rate_comm = 3;
  ss.errors_comm = 4;
  ss.errors_count1 = 5;
  ss.errors_count4 = 8;
  ss.battery_remaining = 87;
  ss.onboard_control_sensors_health_extended = 1;
  out.push_back(make("SysStatus", ss, 2,
                     {{"onboardControlSensorsPresent", 0x0123ABCD},
                      {"onboardControlSensorsEnabled", 0x00FF00FF},
                      {"onboardControlSensorsHealth", 7},
                      {"load", 500},
                      {"voltageBattery", 16200},
                      {"currentBattery", -1},
                      {"dropRateComm", 3},
                      {"errorsComm", 4},
                      {"errorsCount1", 5},
                      {"errorsCount2", 0},
                      {"errorsCount3", 0},
                      {"errorsCount4", 8},
                      {"batteryRemaining", 87},
                      {"onboardControlSensorsPresentExtended", 0},
                      {"onboardControlSensorsEnabledExtended", 0},
                      {"onboardControlSensorsHealthExtended", 1}}));
  CommandLong cl;
  cl.param = {1.0F, 6.0F, 0.5F, -2.0F, 1024.0F, -0.125F, 3.0F};
  cl.command = kCmdDoSetMode;
  cl.target_system = 1;
  cl.target_component = 1;
  cl.confirmation = 2;
  out.push_back(make("CommandLong", cl, 3,
                     {{"_param1", 1.0},
                      {"_param2", 6.0},
                      {"_param3", 0.5},
                      {"_param4", -2.0},
                      {"_param5", 1024.0},
                      {"_param6", -0.125},
                      {"_param7", 3.0},
                      {"command", 176},
                      {"targetSystem", 1},
                      {"targetComponent", 1},
                      {"confirmation", 2}}));
  CommandAck ca;
  ca.command = kCmdComponentArmDisarm;
  ca.result = kResultTemporarilyRejected;
  ca.progress = 50;
  ca.result_param2 = -7;
  ca.target_system = 1;
  ca.target_component = 191;
  out.push_back(make("CommandAck", ca, 4,
                     {{"command", 400},
                      {"result", 1},
                      {"progress", 50},
                      {"resultParam2", -7},
                      {"targetSystem", 1},
                      {"targetComponent", 191}}));
  SetPositionTargetLocalNed sp;
  sp.time_boot_ms = 654321;
  sp.x = 2.5F;
  sp.y = -1.25F;
  sp.z = -1.5F;
  sp.vx = 0.5F;
  sp.vy = -0.25F;
  sp.vz = 0.125F;
  sp.afx = 0.0F;
  sp.yaw = 1.5F;
  sp.yaw_rate = 0.0F;
  sp.type_mask = 0x09C0;
  sp.target_system = 1;
  sp.target_component = 1;
  sp.coordinate_frame = kFrameLocalNed;
  out.push_back(make("SetPositionTargetLocalNed", sp, 5,
                     {{"timeBootMs", 654321},
                      {"x", 2.5},
                      {"y", -1.25},
                      {"z", -1.5},
                      {"vx", 0.5},
                      {"vy", -0.25},
                      {"vz", 0.125},
                      {"afx", 0.0},
                      {"afy", 0.0},
                      {"afz", 0.0},
                      {"yaw", 1.5},
                      {"yawRate", 0.0},
                      {"typeMask", 0x09C0},
                      {"targetSystem", 1},
                      {"targetComponent", 1},
                      {"coordinateFrame", 1}}));
  LocalPositionNed lp;
  lp.time_boot_ms = 1000;
  lp.x = 1;
  lp.y = 2;
  lp.z = -3;
  lp.vx = 0.25F;
  lp.vy = -0.5F;
  lp.vz = 0.75F;
  out.push_back(
      make("LocalPositionNed", lp, 6,
           {{"timeBootMs", 1000}, {"x", 1.0}, {"y", 2.0}, {"z", -3.0}, {"vx", 0.25}, {"vy", -0.5}, {"vz", 0.75}}));
  Attitude at;
  at.time_boot_ms = 2000;
  at.roll = 0.0625F;
  at.pitch = -0.125F;
  at.yaw = 3.0F;
  at.rollspeed = 0.5F;
  at.pitchspeed = -0.5F;
  at.yawspeed = 0.25F;
  out.push_back(make("Attitude", at, 7,
                     {{"timeBootMs", 2000},
                      {"roll", 0.0625},
                      {"pitch", -0.125},
                      {"yaw", 3.0},
                      {"rollspeed", 0.5},
                      {"pitchspeed", -0.5},
                      {"yawspeed", 0.25}}));
  Odometry od;
  od.time_usec = 12'345'678'901ULL;
  od.x = 1.5F;
  od.y = -2.5F;
  od.z = -0.75F;
  od.q = {0.5F, -0.5F, 0.5F, 0.5F};
  od.vx = 0.125F;
  od.vy = 0.25F;
  od.vz = -0.0625F;
  od.rollspeed = 0.01171875F;
  od.pitchspeed = -0.5F;
  od.yawspeed = 2.0F;
  json pose_cov = json::array();
  json vel_cov = json::array();
  for (int i = 0; i < 21; ++i) {
    od.pose_covariance[static_cast<std::size_t>(i)] = 0.25F * static_cast<float>(i);
    od.velocity_covariance[static_cast<std::size_t>(i)] = -0.5F * static_cast<float>(i);
    pose_cov.push_back(0.25 * i);
    vel_cov.push_back(-0.5 * i);
  }
  od.frame_id = kFrameLocalNed;
  od.child_frame_id = kFrameBodyFrd;
  od.reset_counter = 3;
  od.estimator_type = kEstimatorTypeLidar;
  od.quality = -1;
  out.push_back(make("Odometry", od, 8,
                     {{"timeUsec", "12345678901"},
                      {"x", 1.5},
                      {"y", -2.5},
                      {"z", -0.75},
                      {"q", {0.5, -0.5, 0.5, 0.5}},
                      {"vx", 0.125},
                      {"vy", 0.25},
                      {"vz", -0.0625},
                      {"rollspeed", 0.01171875},
                      {"pitchspeed", -0.5},
                      {"yawspeed", 2.0},
                      {"poseCovariance", pose_cov},
                      {"velocityCovariance", vel_cov},
                      {"frameId", 1},
                      {"childFrameId", 12},
                      {"resetCounter", 3},
                      {"estimatorType", 8},
                      {"quality", -1}}));
  BatteryStatus b;
  b.current_consumed = 640;
  b.energy_consumed = 3600;
  b.temperature = 2512;
  b.voltages = {4050, 4040, 4030, 4020, 65535, 65535, 65535, 65535, 65535, 65535};
  b.current_battery = 1250;
  b.id = 0;
  b.battery_function = 1;
  b.type = 1;
  b.battery_remaining = 87;
  b.time_remaining = 420;
  b.charge_state = 1;
  b.voltages_ext = {0, 0, 0, 3900};
  b.mode = 0;
  b.fault_bitmask = 0x10;
  out.push_back(make("BatteryStatus", b, 9,
                     {{"currentConsumed", 640},
                      {"energyConsumed", 3600},
                      {"temperature", 2512},
                      {"voltages", {4050, 4040, 4030, 4020, 65535, 65535, 65535, 65535, 65535, 65535}},
                      {"currentBattery", 1250},
                      {"id", 0},
                      {"batteryFunction", 1},
                      {"type", 1},
                      {"batteryRemaining", 87},
                      {"timeRemaining", 420},
                      {"chargeState", 1},
                      {"voltagesExt", {0, 0, 0, 3900}},
                      {"mode", 0},
                      {"faultBitmask", 0x10}}));
  ExtendedSysState es;
  es.vtol_state = 0;
  es.landed_state = 2;
  out.push_back(make("ExtendedSysState", es, 10, {{"vtolState", 0}, {"landedState", 2}}));
  StatusText st;
  st.severity = 4;
  const char* text = "Offboard lost: holding";
  std::memcpy(st.text.data(), text, std::strlen(text));
  st.id = 0;
  st.chunk_seq = 0;
  out.push_back(make("StatusText", st, 11, {{"severity", 4}, {"text", text}, {"id", 0}, {"chunkSeq", 0}}));
  return out;
}

class Recorder : public FrameHandler {
 public:
  void on_frame(const Frame& f) override { msgids.push_back(f.msgid); }
  std::vector<std::uint32_t> msgids;
};

TEST(MavlinkNpmCrossCheck, EveryMessageIsByteIdenticalToNodeMavlink) {
  if (!have_program("node") || !have_program("npm")) {
    GTEST_SKIP() << "node/npm are not installed: the cross-check against node-mavlink needs them "
                    "(toolchain/setup installs nodejs and npm from toolchain/packages.txt)";
  }
  const auto tool = test::source_dir() / "tests" / "tools" / "mavlink-js";
  ASSERT_TRUE(std::filesystem::exists(tool / "node_modules" / "node-mavlink"))
      << "node-mavlink is not installed in " << tool << ": run toolchain/setup (npm ci there)";
  const std::vector<Case> all = cases();
  json requests = json::array();
  for (const Case& c : all) requests.push_back(c.request);
  const test::TempDir dir("mavlink-js");
  const auto input = dir.write("requests.json", requests.dump());
  const auto output = dir.path() / "frames.txt";
  const std::string cmd =
      "cd '" + tool.string() + "' && node encode.cjs < '" + input.string() + "' > '" + output.string() + "' 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "node encode.cjs failed; output in " << output;
  std::ifstream in(output);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), all.size());
  Recorder r;
  Parser parser(r);
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(hex(all[i].ours), lines[i]) << all[i].name << ": our frame differs from node-mavlink's";
    std::vector<std::uint8_t> theirs;
    for (std::size_t k = 0; k + 1 < lines[i].size(); k += 2) {
      theirs.push_back(static_cast<std::uint8_t>(std::stoi(lines[i].substr(k, 2), nullptr, 16)));
    }
    parser.feed(theirs);
  }
  EXPECT_EQ(r.msgids.size(), all.size()) << "our parser accepts every frame node-mavlink produced";
  EXPECT_EQ(parser.stats().bad_crc, 0U);
}

}  // namespace
}  // namespace ballast::drivers::mavlink
