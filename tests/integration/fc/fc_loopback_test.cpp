// ballast-fc itself, flown in loopback: the program (build/bin/ballast-fc) runs as a child process in
// development mode against the bench of fc_rig.hpp — PX4 emulator over UDP, VN-100 emulator on a pty,
// OS0-64 LEGACY packets over UDP — and is checked from outside, as an operator would: the start-up
// report, the offboard sequence and the setpoint stream at the autopilot, the path from a file flown,
// the scans mapped (map.bt), and a clean stop on SIGTERM with its statistics (stats.json).
#include <atomic>
#include <chrono>
#include <fstream>
#include <mutex>
#include <regex>
#include <sstream>
#include <thread>

#include <fcntl.h>
#include <nlohmann/json.hpp>
#include <octomap/OcTree.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fc_rig.hpp"
#include "rt/clock.hpp"
#include "support/paths.hpp"

extern char** environ;

namespace ballast::fc {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::filesystem::path fc_binary() { return test::binary_dir() / "bin" / "ballast-fc"; }

// A child process with its stdout and stderr collected by reader threads.
class Child {
 public:
  explicit Child(const std::vector<std::string>& argv) {
    int out[2];
    int err[2];
    if (::pipe2(out, O_CLOEXEC) != 0 || ::pipe2(err, O_CLOEXEC) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, err[1], STDERR_FILENO);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const int rc = posix_spawn(&pid_, args[0], &actions, nullptr, args.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(out[1]);
    ::close(err[1]);
    if (rc != 0) {
      pid_ = -1;
      ::close(out[0]);
      ::close(err[0]);
      return;
    }
    out_reader_ = std::thread([this, fd = out[0]] { drain(fd, stdout_); });
    err_reader_ = std::thread([this, fd = err[0]] { drain(fd, stderr_); });
  }
  ~Child() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      (void)wait_exit(std::chrono::seconds(5));
    }
    if (out_reader_.joinable()) out_reader_.join();
    if (err_reader_.joinable()) err_reader_.join();
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  [[nodiscard]] bool started() const { return pid_ > 0; }
  [[nodiscard]] std::string out() const {
    std::lock_guard lock(mutex_);
    return stdout_;
  }
  [[nodiscard]] std::string err() const {
    std::lock_guard lock(mutex_);
    return stderr_;
  }
  void signal(int sig) const { ::kill(pid_, sig); }
  [[nodiscard]] bool running() {
    if (exited_) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) record(status);
    return !exited_;
  }
  /// The exit code, or −1 on a timeout or a death by signal.
  int wait_exit(std::chrono::milliseconds timeout) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (running() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!exited_) return -1;
    if (out_reader_.joinable()) out_reader_.join();
    if (err_reader_.joinable()) err_reader_.join();
    return exit_code_;
  }

 private:
  void drain(int fd, std::string& into) {
    char buf[4096];
    for (;;) {
      const ssize_t n = ::read(fd, buf, sizeof(buf));
      if (n <= 0) break;
      std::lock_guard lock(mutex_);
      into.append(buf, static_cast<std::size_t>(n));
    }
    ::close(fd);
  }
  void record(int status) {
    exited_ = true;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  pid_t pid_ = -1;
  bool exited_ = false;
  int exit_code_ = -1;
  mutable std::mutex mutex_;
  std::string stdout_, stderr_;
  std::thread out_reader_, err_reader_;
};

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class FcLoopback : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(std::filesystem::exists(fc_binary())) << fc_binary() << " (build the ballast-fc target)";
    bench.open();
  }
  std::filesystem::path write_config(const std::string& extra = "", double snapshot_period_s = 1.0) {
    test_rig::ConfigOptions o;
    o.data_dir = (dir.path() / "data").string();
    o.vn100_device = bench.vn100_device;
    o.px4_port = bench.px4_port();
    o.snapshot_period_s = snapshot_period_s;
    o.extra = extra;
    return dir.write("fc.yaml", test_rig::config_text(o));
  }

  test::TempDir dir{"fc-loopback"};
  test_rig::Bench bench;
};

TEST_F(FcLoopback, FliesOffboardMapsScansFollowsThePathAndStopsCleanlyOnSigterm) {
  const auto path_file = dir.write("path.yaml", test_rig::kPathText);
  const auto config = write_config();
  Child fc({fc_binary().string(), "--dev", "--config", config.string(), "--path", path_file.string()});
  ASSERT_TRUE(fc.started());

  // The bench runs in real time until the path is flown and a few seconds of scans went out.
  const std::regex lidar_port(R"(udp 127\.0\.0\.1:(\d+))");
  const auto start = std::chrono::steady_clock::now();
  const auto elapsed_s = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  std::uint64_t frames_at_path_end = 0;
  bool path_done = false;
  while (elapsed_s() < 30.0 && fc.running()) {
    const TimeNs now = rt::monotonic_now_ns();
    if (!bench.lidar_destination) {
      std::smatch m;
      const std::string out = fc.out();
      if (std::regex_search(out, m, lidar_port)) bench.set_lidar_port(static_cast<std::uint16_t>(std::stoi(m[1])));
    }
    (void)bench.step(now);
    const bool at_end = (bench.position_enu - Eigen::Vector3d(1.0, 1.0, 1.0)).norm() < 0.02;
    if (at_end && !path_done) {
      path_done = true;
      frames_at_path_end = bench.frames_sent;
    }
    if (path_done && bench.frames_sent >= frames_at_path_end + 10 && bench.frames_sent >= 40) break;
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  const std::string report = fc.out();
  ASSERT_TRUE(fc.running()) << "ballast-fc exited early\nstdout:\n" << report << "\nstderr:\n" << fc.err();

  // The operator's view at start-up: cores, real-time state, devices, the task table with budgets.
  EXPECT_THAT(report, HasSubstr("ballast-fc start-up report"));
  EXPECT_THAT(report, HasSubstr("mode        development (--dev)"));
  EXPECT_THAT(report, HasSubstr("cores"));
  EXPECT_THAT(report, HasSubstr("real-time"));
  EXPECT_THAT(report, HasSubstr("OS-0-64"));
  EXPECT_THAT(report, HasSubstr("VN-100 on " + bench.vn100_device));
  EXPECT_THAT(report, HasSubstr("task table"));
  for (const char* task : {"lidar", "imu", "autopilot", "guidance", "mapping", "health", "logger"}) {
    EXPECT_TRUE(std::regex_search(report, std::regex(std::string("\n    ") + task + " +[0-9.]+ +[0-9]+ +(big|little)")))
        << task << " row missing from the task table:\n"
        << report;
  }
  EXPECT_THAT(report, HasSubstr("budget_us"));

  // The autopilot saw the offboard sequence and a steady setpoint stream; the path was flown.
  EXPECT_TRUE(bench.px4->offboard()) << report << fc.err();
  EXPECT_TRUE(bench.px4->armed());
  EXPECT_EQ(bench.px4->offboard_rejections(), 0U) << "the warm-up must precede the switch";
  EXPECT_GT(bench.px4->setpoints_received(), 60U);
  EXPECT_TRUE(path_done) << "the vehicle (tracking the setpoints) never reached the path's end; at "
                         << bench.position_enu.transpose();
  EXPECT_GE(bench.frames_sent, 40U);

  fc.signal(SIGTERM);
  const int code = fc.wait_exit(std::chrono::seconds(10));
  const std::string out = fc.out();
  const std::string err = fc.err();
  ASSERT_EQ(code, 0) << "stdout:\n" << out << "\nstderr:\n" << err;
  EXPECT_THAT(out, HasSubstr("SIGTERM: stopping"));
  EXPECT_THAT(out, HasSubstr("ballast-fc statistics"));
  EXPECT_THAT(out, HasSubstr("exec_max"));
  // Development mode says what it runs without exactly once, and only when something is missing.
  const bool missing = report.find("MISSING") != std::string::npos;
  EXPECT_EQ(count(err, "development mode (--dev)"), missing ? 1U : 0U) << err;

  // stats.json: every task ran, the scans were mapped with IMU deskew, the path started and finished.
  const auto data = dir.path() / "data";
  const auto stats = nlohmann::json::parse(read_file(data / "stats.json"), nullptr, false);
  ASSERT_FALSE(stats.is_discarded()) << read_file(data / "stats.json");
  for (const auto& t : stats["tasks"]) EXPECT_GT(t["runs"].get<std::uint64_t>(), 0U) << t["name"];
  const auto& c = stats["counters"];
  EXPECT_GE(c["scans_integrated"].get<std::uint64_t>(), 20U) << stats.dump(2);
  EXPECT_GE(c["scans_deskewed_with_imu"].get<std::uint64_t>(), 10U) << "the VN-100 fed the deskew";
  EXPECT_EQ(c["scans_rejected"].get<std::uint64_t>(), 0U);
  EXPECT_GT(c["returns_integrated"].get<std::uint64_t>(), 100'000U);
  EXPECT_GT(c["gyro_samples"].get<std::uint64_t>(), 200U);
  EXPECT_EQ(c["paths_started"].get<std::uint64_t>(), 1U);
  EXPECT_EQ(c["paths_completed"].get<std::uint64_t>(), 1U);
  EXPECT_EQ(c["failsafe_holds"].get<std::uint64_t>(), 0U);
  EXPECT_GE(c["snapshots_written"].get<std::uint64_t>(), 2U) << "periodic snapshots (1 s) and the final one";
  EXPECT_EQ(stats["autopilot"]["phase"], "active");
  EXPECT_EQ(stats["autopilot"]["bad_crc"].get<std::uint64_t>(), 0U);
  EXPECT_EQ(stats["imu"]["bad_crc"].get<std::uint64_t>(), 0U);
  EXPECT_EQ(stats["lidar"]["packets_wrong_size"].get<std::uint64_t>(), 0U);
  EXPECT_TRUE(std::filesystem::exists(data / "startup-report.txt"));

  // map.bt is an OctoMap the standard library reads: the room's walls are occupied, its middle free.
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary((data / "map.bt").string()));
  EXPECT_NEAR(tree.getResolution(), 0.1, 1e-9);
  std::size_t occupied = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) occupied += tree.isNodeOccupied(*it) ? 1 : 0;
  EXPECT_GT(occupied, 1000U);
  const auto state = [&](double x, double y, double z) {
    const octomap::OcTreeNode* n = tree.search(x, y, z);
    return n == nullptr             ? std::string("unknown")
           : tree.isNodeOccupied(n) ? std::string("occupied")
                                    : std::string("free");
  };
  EXPECT_EQ(state(2.95, 0.0, 1.0), "occupied") << "east wall";
  EXPECT_EQ(state(-2.95, 0.5, 1.0), "occupied") << "west wall";
  EXPECT_EQ(state(0.5, 2.45, 1.0), "occupied") << "north wall";
  EXPECT_EQ(state(-2.05, -1.55, 2.45), "occupied") << "ceiling (the OS0 sees up to 45° above the horizon)";
  EXPECT_EQ(state(0.0, -1.0, 1.0), "free");
  EXPECT_EQ(state(1.5, 1.0, 0.5), "free");
}

TEST_F(FcLoopback, CheckConfigValidatesWithoutOpeningAnything) {
  const auto good = write_config();
  Child ok({fc_binary().string(), "--check-config", good.string()});
  ASSERT_EQ(ok.wait_exit(std::chrono::seconds(10)), 0) << ok.err();
  EXPECT_THAT(ok.out(), HasSubstr("valid (7 tasks scheduled)"));

  std::string text = read_file(good);
  text.replace(text.find("resolution_m: 0.1"), 17, "resolution_m: -1");
  const auto bad = dir.write("bad.yaml", text);
  Child refused({fc_binary().string(), "--check-config", bad.string()});
  ASSERT_EQ(refused.wait_exit(std::chrono::seconds(10)), 1);
  EXPECT_TRUE(std::regex_search(refused.err(), std::regex(R"(bad\.yaml:\d+:\d+: map\.resolution_m: must be in)")))
      << refused.err();

  // The configuration the package installs is valid; on this machine its devices are missing, which
  // --check-config notes (start-up opens them).
  const auto installed = test::source_dir() / "toolchain" / "deploy" / "ballast-fc.yaml";
  Child shipped({fc_binary().string(), "--check-config", installed.string()});
  ASSERT_EQ(shipped.wait_exit(std::chrono::seconds(10)), 0) << shipped.err();
  EXPECT_THAT(shipped.out(), HasSubstr("valid"));
}

TEST_F(FcLoopback, FlightModeRefusesWithoutRealTimePermissionsNamingTheGrant) {
  // Without CAP_SYS_NICE/CAP_IPC_LOCK (dropped from the bounding set, so even root loses them) and with
  // RLIMIT_RTPRIO 0 and a small RLIMIT_MEMLOCK, flight mode must refuse before opening any device.
  const auto config = write_config();
  Child fc({"/usr/bin/prlimit", "--rtprio=0:0", "--memlock=65536:65536", "/usr/bin/setpriv",
            "--bounding-set=-sys_nice,-ipc_lock", "--inh-caps=-all", fc_binary().string(), "--config",
            config.string()});
  ASSERT_TRUE(fc.started());
  const int code = fc.wait_exit(std::chrono::seconds(10));
  const std::string err = fc.err();
  ASSERT_EQ(code, 1) << "stdout:\n" << fc.out() << "\nstderr:\n" << err;
  EXPECT_THAT(err, HasSubstr("flight mode refuses to start without real-time guarantees"));
  EXPECT_THAT(err, HasSubstr("RLIMIT_RTPRIO is 0"));
  EXPECT_THAT(err, HasSubstr("LimitRTPRIO=95"));
  EXPECT_THAT(err, HasSubstr("RLIMIT_MEMLOCK is 64 KiB"));
  EXPECT_THAT(err, HasSubstr("LimitMEMLOCK=infinity"));
  EXPECT_THAT(fc.out(), Not(HasSubstr("start-up report")));
  EXPECT_EQ(bench.px4->setpoints_received(), 0U);
}

TEST_F(FcLoopback, StartUpFailureNamesTheDevice) {
  std::string text = read_file(write_config());
  text.replace(text.find(bench.vn100_device), bench.vn100_device.size(), "/dev/ballast-no-such-tty");
  const auto config = dir.write("nodev.yaml", text);
  Child fc({fc_binary().string(), "--dev", "--config", config.string()});
  ASSERT_EQ(fc.wait_exit(std::chrono::seconds(10)), 1);
  EXPECT_THAT(
      fc.err(),
      HasSubstr(
          "start-up failed: imu: vn100: serial /dev/ballast-no-such-tty: open failed: No such file or directory"));
}

}  // namespace
}  // namespace ballast::fc
