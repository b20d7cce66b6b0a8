// `ballast-sim serve` as the program the HIL rig runs: a child process serving a scenario file, received
// by the real Ouster driver and DroneCAN node; SIGTERM stops it cleanly (links and sockets removed); bad
// arguments get one line on stderr and exit 2.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include "drivers/autopilot/can_transport.hpp"
#include "drivers/autopilot/dronecan_node.hpp"
#include "drivers/io/clock.hpp"
#include "drivers/ouster/ouster_driver.hpp"
#include "serve_rig.hpp"
#include "sim/serve_devices.hpp"

extern char** environ;

namespace ballast::test {
namespace {

namespace ouster = drivers::ouster;

std::string program() { return (binary_dir() / "bin" / "ballast-sim").string(); }

/// A child process with its stdout and stderr on pipes (non-blocking reads).
class Child {
 public:
  explicit Child(const std::vector<std::string>& args) {
    int out[2];
    int err[2];
    if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], 1);
    posix_spawn_file_actions_adddup2(&actions, err[1], 2);
    std::vector<char*> argv;
    argv.reserve(args.size() + 2);
    std::string path = program();
    argv.push_back(path.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, path.c_str(), &actions, nullptr, argv.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
    ::close(out[1]);
    ::close(err[1]);
    out_ = out[0];
    err_ = err[0];
    ::fcntl(out_, F_SETFL, O_NONBLOCK);
    ::fcntl(err_, F_SETFL, O_NONBLOCK);
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
    if (out_ >= 0) ::close(out_);
    if (err_ >= 0) ::close(err_);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  [[nodiscard]] bool started() const { return pid_ > 0; }
  void drain() {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(out_, buf, sizeof(buf));
      if (n <= 0) break;
      out_text_.append(buf, static_cast<std::size_t>(n));
    }
    for (;;) {
      const ssize_t n = ::read(err_, buf, sizeof(buf));
      if (n <= 0) break;
      err_text_.append(buf, static_cast<std::size_t>(n));
    }
  }
  /// Waits up to `timeout` for `text` on stdout.
  bool wait_for_output(const std::string& text, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      drain();
      if (out_text_.find(text) != std::string::npos) return true;
      pollfd p{out_, POLLIN, 0};
      ::poll(&p, 1, 20);
    }
    return false;
  }
  /// Waits up to `timeout` for the exit; the exit code, or -1 (still running or killed by a signal).
  int wait_exit(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    for (;;) {  // looks at least once, even with a zero timeout
      drain();
      int status = 0;
      const pid_t r = ::waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        exited_ = true;
        drain();
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      if (std::chrono::steady_clock::now() >= end) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  void signal(int sig) const { ::kill(pid_, sig); }
  [[nodiscard]] const std::string& out() const { return out_text_; }
  [[nodiscard]] const std::string& err() const { return err_text_; }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  int err_ = -1;
  bool exited_ = false;
  std::string out_text_;
  std::string err_text_;
};

class ScanCounter final : public ouster::ScanSink {
 public:
  ScanCounter(std::uint16_t rings, std::uint16_t columns) {
    for (auto& s : scans_) s.reset(rings, columns);
  }
  LidarScan* acquire_scan() override { return &scans_[next_++ % scans_.size()]; }
  void publish_scan(LidarScan& scan) override {
    ++published;
    complete += scan.complete() ? 1 : 0;
  }
  std::size_t published = 0;
  std::size_t complete = 0;

 private:
  std::array<LidarScan, 2> scans_{};
  std::size_t next_ = 0;
};

// The program serves a scenario file for 0.6 simulated seconds on the Ouster UDP link and the local CAN
// bus; the real drivers receive it; the metadata it writes describes what it sent.
TEST(ServeProgram, ServesAScenarioFileToTheDriversAndExits) {
  TempDir dir("serve-program");
  const auto scenario = dir.write("box.yaml", box_scenario_yaml());
  const auto metadata = dir.path() / "os0.json";
  const auto can_path = dir.path() / "can.sock";
  const auto vn100_link = dir.path() / "vn100";

  // The driver first (ephemeral port), with the sensor the program will describe.
  auto json = sim::served_metadata_json(box_scenario().lidar, ouster::LidarProfile::kRng19Rfl8Sig16Nir16, 7502, 7503);
  ASSERT_TRUE(json.ok());
  auto info = ouster::parse_metadata(*json, "expected");
  ASSERT_TRUE(info.ok());
  ScanCounter scans(info->beams, info->columns_per_frame);
  ouster::OusterDriverConfig dc;
  dc.bind_address = "127.0.0.1";
  dc.lidar_port = 0;
  dc.receive_imu = false;
  dc.silence_flush_ns = 60 * kNsPerS;  // a slow (sanitizer) build pauses between packets: do not split frames
  auto driver = ouster::OusterDriver::open(*info, dc, scans, nullptr);
  ASSERT_TRUE(driver.ok()) << driver.error().message;

  Child child({"serve", "--scenario", scenario.string(), "--ouster-udp",
               "127.0.0.1:" + std::to_string(driver.value()->lidar_port()), "--ouster-imu-port", "0", "--ouster-format",
               "rng19", "--ouster-metadata", metadata.string(), "--imu-pty", vn100_link.string(), "--can",
               "local:" + can_path.string(), "--seconds", "0.6", "--status-period", "0.2"});
  ASSERT_TRUE(child.started());
  ASSERT_TRUE(child.wait_for_output("serving", std::chrono::seconds(30))) << child.out() << child.err();
  EXPECT_TRUE(std::filesystem::is_symlink(vn100_link));
  auto transport = drivers::dronecan::LocalCanTransport::connect(can_path.string());
  ASSERT_TRUE(transport.ok()) << transport.error().message;
  drivers::dronecan::DroneCanNode node(drivers::dronecan::NodeConfig{}, transport.value());
  int code = -1;
  const TimeNs t0 = drivers::io::monotonic_now_ns();
  while (drivers::io::monotonic_now_ns() - t0 < 120 * kNsPerS) {  // it exits after 0.6 simulated seconds
    (void)driver.value()->poll(2 * kNsPerMs);
    node.step(drivers::io::monotonic_now_ns(), 0);
    code = child.wait_exit(std::chrono::milliseconds(0));
    if (code != -1) break;
  }
  for (int i = 0; i < 10; ++i) (void)driver.value()->poll(2 * kNsPerMs);
  EXPECT_EQ(code, 0) << child.err();
  EXPECT_NE(child.out().find("served: sim 0.6 s"), std::string::npos) << child.out();
  EXPECT_NE(child.out().find("stopped (time served)"), std::string::npos) << child.out();
  EXPECT_GE(scans.complete, 4U) << "0.6 s at 10 Hz";
  EXPECT_EQ(driver.value()->assembler().stats().packets_wrong_size, 0U);
  EXPECT_GE(node.stats().battery_infos, 3U);

  auto written = ouster::load_metadata(metadata);
  ASSERT_TRUE(written.ok()) << written.error().message;
  EXPECT_EQ(written->profile, ouster::LidarProfile::kRng19Rfl8Sig16Nir16);
  EXPECT_EQ(written->columns_per_frame, 1024);
  EXPECT_EQ(written->frequency_hz, 10);
  EXPECT_EQ(written->udp_port_lidar, driver.value()->lidar_port());
  EXPECT_EQ(written->beam_altitude_deg, info->beam_altitude_deg);
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(vn100_link))) << "link removed at exit";
  EXPECT_FALSE(std::filesystem::exists(can_path)) << "bus socket removed at exit";
}

TEST(ServeProgram, SigtermStopsItCleanly) {
  TempDir dir("serve-program");
  const auto scenario = dir.write("box.yaml", box_scenario_yaml());
  const auto vn100_link = dir.path() / "vn100";
  Child child({"serve", "--scenario", scenario.string(), "--imu-pty", vn100_link.string(), "--status-period", "0"});
  ASSERT_TRUE(child.started());
  ASSERT_TRUE(child.wait_for_output("serving", std::chrono::seconds(30))) << child.out() << child.err();
  EXPECT_NE(child.out().find("/dev/pts/"), std::string::npos) << "the pty slave is printed: " << child.out();
  ASSERT_TRUE(std::filesystem::is_symlink(vn100_link));
  EXPECT_EQ(child.wait_exit(std::chrono::milliseconds(200)), -1) << "runs until stopped";
  child.signal(SIGTERM);
  EXPECT_EQ(child.wait_exit(std::chrono::seconds(3)), 0) << child.err();
  EXPECT_NE(child.out().find("stopped by signal"), std::string::npos) << child.out();
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(vn100_link)));
}

// Every bad argument: exit 2 and exactly one line on stderr, naming the option.
TEST(ServeProgram, BadArgumentsGetOneLineAndExit2) {
  TempDir dir("serve-program");
  const auto scenario = dir.write("box.yaml", box_scenario_yaml()).string();
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"serve"}, "--scenario"},
      {{"serve", "--scenario", scenario}, "nothing to serve"},
      {{"serve", "--scenario", scenario, "--ouster-udp", "127.0.0.1"}, "--ouster-udp"},
      {{"serve", "--scenario", scenario, "--ouster-udp", "nowhere:7502"}, "--ouster-udp"},
      {{"serve", "--scenario", scenario, "--ouster-udp", "127.0.0.1:70000"}, "--ouster-udp"},
      {{"serve", "--scenario", scenario, "--ouster-udp", "127.0.0.1:7502", "--ouster-format", "dual"},
       "--ouster-format"},
      {{"serve", "--scenario", scenario, "--ouster-format", "rng19"}, "--ouster-udp"},
      {{"serve", "--scenario", scenario, "--mavlink-udp", "0"}, "--mavlink-udp"},
      {{"serve", "--scenario", scenario, "--can", "local:"}, "--can"},
      {{"serve", "--scenario", scenario, "--can", "a/b"}, "--can"},
      {{"serve", "--scenario", scenario, "--imu-pty", "-", "--speed", "0"}, "--speed"},
      {{"serve", "--scenario", scenario, "--imu-pty", "-", "--speed", "fast"}, "speed"},
      {{"serve", "--scenario", scenario, "--imu-pty", "-", "--seconds", "-1"}, "--seconds"},
      {{"serve", "--scenario", scenario, "--imu-pty", "-", "--bogus"}, "bogus"},
  };
  for (const auto& [args, names] : cases) {
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    SCOPED_TRACE(joined);
    Child child(args);
    ASSERT_TRUE(child.started());
    EXPECT_EQ(child.wait_exit(std::chrono::seconds(10)), 2);
    const std::string& err = child.err();
    EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err;
    EXPECT_NE(err.find(names), std::string::npos) << err;
  }
}

TEST(ServeProgram, HelpListsTheWires) {
  Child child({"serve", "--help"});
  ASSERT_TRUE(child.started());
  EXPECT_EQ(child.wait_exit(std::chrono::seconds(10)), 0);
  for (const char* option : {"--ouster-udp", "--ouster-format", "--imu-pty", "--mavlink-udp", "--can", "--speed"}) {
    EXPECT_NE(child.out().find(option), std::string::npos) << option;
  }
}

}  // namespace
}  // namespace ballast::test
