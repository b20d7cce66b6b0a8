// ballast-fc: the flight program (src/fc/flight_stack.hpp). Reads the configuration, refuses flight mode
// without real-time permissions, opens the devices, pre-allocates, prints the start-up report, runs the
// task table until SIGINT/SIGTERM (or --duration-s), then stops cleanly and prints and writes the per-task
// statistics. `--check-config FILE` only validates. docs/deployment.md is the operator's guide.
//
// Exit status: 0 after a clean stop (or a valid --check-config), 1 when the configuration or start-up
// fails (the message names the file, key or device and the reason), 2 for a bad command line.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>

#include <signal.h>

#include "cli/options.hpp"
#include "fc/flight_config.hpp"
#include "fc/flight_stack.hpp"

namespace {

namespace fc = ballast::fc;

constexpr const char* kDefaultConfig = "/etc/ballast/ballast-fc.yaml";

void print(const std::string& text) {
  std::fputs(text.c_str(), stdout);
  std::fflush(stdout);  // the report must reach journald (or a pipe) now, not at exit
}

void note_to_stderr(std::string_view line) noexcept {
  std::fprintf(stderr, "%.*s\n", static_cast<int>(line.size()), line.data());
}

int check_config(const ballast::cli::Options& options, const std::string& path) {
  auto config = fc::load_flight_config(path);
  if (!config) {
    std::fprintf(stderr, "%s\n", config.error().message.c_str());
    return 1;
  }
  std::size_t scheduled = 0;
  for (const auto& t : config->tasks) scheduled += t.enabled ? 1 : 0;
  print(path + ": valid (" + std::to_string(scheduled) + " tasks scheduled)\n");
  // Files and devices are opened at start-up; say now which ones are not there on this machine.
  const auto note_missing = [&](const std::string& what, const std::string& file) {
    if (!file.empty() && !std::filesystem::exists(file)) {
      print("  note: " + what + " " + file + " does not exist here (start-up opens it)\n");
    }
  };
  note_missing("lidar.metadata_file", config->lidar.metadata_file);
  if (config->imu.enabled) note_missing("imu.device", config->imu.device);
  if (config->autopilot.link == fc::AutopilotLink::serial)
    note_missing("autopilot.serial.device", config->autopilot.serial_device);
  if (!config->path_file.empty()) {
    auto path_points = fc::load_path_file(config->path_file);
    if (!path_points) {
      std::fprintf(stderr, "%s\n", path_points.error().message.c_str());
      return 1;
    }
  }
  (void)options;
  return 0;
}

int run(const ballast::cli::Options& options) {
  if (options.has("check-config")) return check_config(options, options.get("check-config"));

  const std::string config_path = options.get("config");
  auto loaded = fc::load_flight_config(config_path);
  if (!loaded) {
    std::fprintf(stderr, "%s\n", loaded.error().message.c_str());
    return 1;
  }
  fc::FlightConfig config = std::move(loaded.value());
  if (options.has("data-dir")) config.data_dir = options.get("data-dir");
  if (options.has("path")) config.path_file = options.get("path");
  double duration_s = 0.0;
  if (options.has("duration-s")) {
    const auto d = options.get_double("duration-s");
    if (!d) return 2;
    if (!(*d > 0.0) || !std::isfinite(*d)) {
      options.error("--duration-s must be a positive number of seconds");
      return 2;
    }
    duration_s = *d;
  }
  ballast::mission::Path path;
  if (!config.path_file.empty()) {
    auto p = fc::load_path_file(config.path_file);
    if (!p) {
      std::fprintf(stderr, "%s\n", p.error().message.c_str());
      return 1;
    }
    path = std::move(p.value());
  }

  // SIGINT/SIGTERM are blocked before any thread exists (the rate-group threads inherit the mask) and
  // taken synchronously below: no asynchronous handler runs inside a real-time task.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGINT);
  sigaddset(&stop_signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  fc::StackOptions stack_options;
  stack_options.development = options.has("dev");
  stack_options.notice = &note_to_stderr;
  auto created = fc::FlightStack::create(config, stack_options);
  if (!created) {
    std::fprintf(stderr, "ballast-fc: start-up failed: %s\n", created.error().message.c_str());
    return 1;
  }
  fc::FlightStack& stack = *created.value();
  if (!path.empty() && !stack.submit_path(path)) {
    std::fprintf(stderr, "ballast-fc: %s: %zu waypoints do not fit guidance.max_waypoints (%zu)\n",
                 config.path_file.c_str(), path.size(), config.guidance.max_waypoints);
    return 1;
  }
  if (auto started = stack.start(); !started.ok()) {
    std::fprintf(stderr, "ballast-fc: start-up failed: %s\n", started.error().message.c_str());
    return 1;
  }
  std::string report = stack.startup_report();
  report += std::string("  path        ") +
            (path.empty() ? "none: holding position until one is given"
                          : config.path_file + " (" + std::to_string(path.size()) +
                                " waypoints), flown once the autopilot is in offboard") +
            "\n";
  print(report);
  {
    std::ofstream out(stack.data_dir() / "startup-report.txt", std::ios::trunc);
    out << report;
  }
  print("ballast-fc: running; SIGINT or SIGTERM stops\n");

  timespec started_at{};
  clock_gettime(CLOCK_MONOTONIC, &started_at);
  int signal_number = 0;
  for (;;) {
    const timespec wait{0, 200'000'000};
    siginfo_t info{};
    const int got = sigtimedwait(&stop_signals, &info, &wait);
    if (got > 0) {
      signal_number = got;
      break;
    }
    if (duration_s > 0.0) {
      timespec now{};
      clock_gettime(CLOCK_MONOTONIC, &now);
      const double elapsed_s = static_cast<double>(now.tv_sec - started_at.tv_sec) +
                               1e-9 * static_cast<double>(now.tv_nsec - started_at.tv_nsec);
      if (elapsed_s >= duration_s) break;
    }
  }
  print(signal_number != 0
            ? std::string("ballast-fc: ") + (signal_number == SIGINT ? "SIGINT" : "SIGTERM") + ": stopping\n"
            : std::string("ballast-fc: --duration-s reached: stopping\n"));
  const ballast::Status stopped = stack.stop();
  print(stack.statistics_report());
  print("ballast-fc: statistics written to " + (stack.data_dir() / "stats.json").string() + ", map to " +
        (stack.data_dir() / "map.bt").string() + "\n");
  if (!stopped.ok()) {
    std::fprintf(stderr, "ballast-fc: %s\n", stopped.error().message.c_str());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  ballast::cli::Options options("ballast-fc",
                                "the Ballast flight program: drivers, mapping and guidance on the rt executive");
  options.value("config", "FILE", "configuration (docs/deployment.md)", kDefaultConfig)
      .value("check-config", "FILE", "validate FILE and exit (0 valid, 1 not)")
      .flag("dev", "development mode: run without real-time permissions (said once on stderr); not for flight")
      .value("path", "FILE", "a path (waypoints: [...]) to fly once the autopilot is in offboard")
      .value("data-dir", "DIR", "where map.bt, stats.json and startup-report.txt go (overrides data_dir)")
      .value("duration-s", "S", "stop after S seconds (default: run until SIGINT/SIGTERM)")
      .epilog(
          "Examples:\n"
          "  ballast-fc --check-config /etc/ballast/ballast-fc.yaml\n"
          "  ballast-fc --dev --config my.yaml --data-dir /tmp/run1\n"
          "On the board it runs as the systemd service ballast-fc.service (journalctl -u ballast-fc).");
  switch (options.parse(argc, argv)) {
    case ballast::cli::Options::Outcome::kExitOk:
      return 0;
    case ballast::cli::Options::Outcome::kExitError:
      return 2;
    case ballast::cli::Options::Outcome::kRun:
      break;
  }
  return run(options);
}
