// ballast-mission: the whole inspection mission, flown in lockstep with the tank simulator (docs/mission.md).
//
//   ballast-mission --scenario sim18 --out out/sim18
//
// The same task code as the flight program (the rt executive's mapping and guidance tasks, the planners on
// the robot's own map) runs against the simulator as fast as the machine allows; the report, the maps, the
// trajectory and a picture land in --out.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "autonomy/checkpoint.hpp"
#include "autonomy/mission_log.hpp"
#include "autonomy/mission_report.hpp"
#include "autonomy/mission_runner.hpp"
#include "cli/options.hpp"
#include "mission/map/metrics.hpp"
#include "mission/map/octomap_io.hpp"
#include "sim/ground_truth.hpp"
#include "sim/scenario.hpp"
#include "sitl/harness.hpp"

namespace {

using namespace ballast;

/// (mode name, value) for every mode whose value `keep` accepts, in the modes' order.
template <typename Keep>
std::vector<std::pair<std::string, double>> per_mode(const std::array<double, 16>& values, Keep keep) {
  std::vector<std::pair<std::string, double>> out;
  for (std::size_t m = 0; m < values.size(); ++m) {
    if (keep(values[m])) out.emplace_back(mission::to_string(static_cast<mission::Mode>(m)), values[m]);
  }
  return out;
}

/// Paces the lockstep run to at most `speed_up` × real time (0 = as fast as possible).
class PacedRecorder final : public autonomy::MissionObserver {
 public:
  PacedRecorder(autonomy::MissionRecorder& inner, double speed_up, sim::Simulator& sim)
      : inner_(inner), speed_up_(speed_up), sim_(sim) {}
  /// The mode the robot was in when the run's closest approach to the world happened.
  [[nodiscard]] mission::Mode closest_mode() const { return closest_mode_; }
  /// Simulated seconds spent in each mode (between guidance ticks, charged to the mode of the earlier tick).
  [[nodiscard]] std::vector<std::pair<std::string, double>> seconds_by_mode() const {
    return per_mode(seconds_by_mode_, [](double s) { return s > 0.0; });
  }
  /// The closest approach per mode flown in (the simulator's clearance, taken every tick).
  [[nodiscard]] std::vector<std::pair<std::string, double>> clearance_by_mode() const {
    return per_mode(by_mode_, [](double m) { return m < 1e8; });
  }
  void on_event(const autonomy::MissionEvent& e) override { inner_.on_event(e); }
  void on_progress(const autonomy::MissionProgress& p) override { inner_.on_progress(p); }
  void on_tick(TimeNs now, const Pose& pose, mission::Mode mode, std::int32_t compartment) override {
    inner_.on_tick(now, pose, mode, compartment);
    const auto m = static_cast<std::size_t>(mode);
    if (m < by_mode_.size()) {
      by_mode_[m] = std::min(by_mode_[m], sim_.take_window_clearance_m());
      if (last_tick_ns_ >= 0 && now > last_tick_ns_) seconds_by_mode_[last_mode_] += ns_to_seconds(now - last_tick_ns_);
      last_tick_ns_ = now;
      last_mode_ = m;
    }
    if (sim_.closest_approach().stamp_ns != closest_ns_) {
      closest_ns_ = sim_.closest_approach().stamp_ns;
      closest_mode_ = mode;
    }
    if (speed_up_ <= 0.0) return;
    if (first_ns_ < 0) {
      first_ns_ = now;
      wall_start_ = std::chrono::steady_clock::now();
      return;
    }
    const auto due = wall_start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                       std::chrono::duration<double>(ns_to_seconds(now - first_ns_) / speed_up_));
    std::this_thread::sleep_until(due);
  }

 private:
  autonomy::MissionRecorder& inner_;
  double speed_up_ = 0.0;
  sim::Simulator& sim_;
  std::array<double, 16> by_mode_ = [] {
    std::array<double, 16> a{};
    a.fill(1e9);
    return a;
  }();
  std::array<double, 16> seconds_by_mode_{};
  TimeNs last_tick_ns_ = -1;
  std::size_t last_mode_ = 0;
  TimeNs closest_ns_ = -1;
  mission::Mode closest_mode_ = mission::Mode::kIdle;
  TimeNs first_ns_ = -1;
  std::chrono::steady_clock::time_point wall_start_;
};

template <typename F>
void write_or_warn(const std::filesystem::path& file, F&& write, bool& ok) {
  const Status s = write(file);
  if (!s.ok()) {
    std::fprintf(stderr, "ballast-mission: %s\n", s.error().message.c_str());
    ok = false;
  }
}

}  // namespace

int main(int argc, char** argv) {
  cli::Options options("ballast-mission",
                       "fly the whole inspection mission of a tank in the simulator, in lockstep, and report it");
  options.value("scenario", "NAME|FILE", "built-in scenario (sim18, exp1, exp2, exp3) or a scenario YAML file")
      .value("out", "DIR", "output folder (created)")
      .value("seed", "N", "overrides the scenario's seed (sensor noise, blueprint errors, planner samples)")
      .value("speed-up", "X", "run at most X times faster than real time (0 = as fast as possible)", "0")
      .flag("realtime", "run at real time (the same as --speed-up 1)")
      .value("res", "M", "map voxel edge, m", "0.05")
      .value("threads", "N",
             "threads the mapping task splits each scan over, and GVI its gains (same result for any N)", "2")
      .value("battery-swaps", "N",
             "sorties after the first when the battery reaches its reserve (one that achieves nothing ends it)", "24")
      .value("max-seconds", "S", "simulated time after which the robot returns home", "7200")
      .value("hold-returns", "N",
             "a map voxel that has held N LiDAR returns stays an obstacle for the planners' collision checks, "
             "however often rays pass beside it later (thin structure; 0 = off; --resume keeps the checkpoint's)",
             "0")
      .value("gvi-passes", "N",
             "GVI plan-and-fly passes per compartment, 1-4 (a later pass plans only what is left unseen: more "
             "coverage for more flight; --resume keeps the checkpoint's)",
             "1")
      .value("resume", "DIR", "continue an interrupted mission from DIR's log (a new sortie from home)")
      .value("entry", "X,Y,Z[,YAW]",
             "put the robot down at another hatch: start and land at X,Y,Z (m, world) facing YAW (deg, 0 = +x) "
             "instead of the scenario's start (with --resume: the next sortie enters from there)")
      .flag("quiet", "no progress line")
      .epilog(
          "Writes DIR/report.json, report.md, events.jsonl, path.csv, cameras.csv, map.bt, coverage.ot,\n"
          "coverage.ply and plan.png. Exit status: 0 mission completed (every compartment inspected,\n"
          "home, no collision), 1 not completed (the reason is printed and in the report), 2 bad input.\n"
          "docs/mission.md explains the modes and every report field.");
  switch (options.parse(argc, argv)) {
    case cli::Options::Outcome::kExitOk:
      return 0;
    case cli::Options::Outcome::kExitError:
      return 2;
    case cli::Options::Outcome::kRun:
      break;
  }
  // A resumed mission takes its scenario, seed, resolution, GVI passes and hold threshold from the checkpoint.
  std::optional<autonomy::Checkpoint> resume;
  if (options.has("resume")) {
    auto c = autonomy::read_checkpoint(options.get("resume"), nullptr, nullptr);
    if (!c.ok()) {
      options.error(c.error().message);
      return 2;
    }
    resume = std::move(c).value();
  }
  if ((!options.has("scenario") && !resume) || (!options.has("out") && !resume)) {
    options.error("--scenario and --out are required, or --resume DIR (try --help)");
    return 2;
  }
  const auto speed_up = options.get_double("speed-up");
  const auto res = options.get_double("res");
  const auto swaps = options.get_int("battery-swaps");
  const auto max_seconds = options.get_double("max-seconds");
  const auto threads = options.get_int("threads");
  const auto gvi_passes = options.get_int("gvi-passes");
  const auto hold_returns = options.get_int("hold-returns");
  if (!speed_up || !res || !swaps || !max_seconds || !threads || !gvi_passes || !hold_returns) return 2;
  if (*hold_returns < 0 || *hold_returns > 65535) {
    options.error("--hold-returns must be in [0, 65535]");
    return 2;
  }
  if (*gvi_passes < 1 || *gvi_passes > 4) {
    options.error("--gvi-passes must be in [1, 4]");
    return 2;
  }
  if (*threads < 1 || *threads > 16) {
    options.error("--threads must be in [1, 16]");
    return 2;
  }
  if (*res < autonomy::kMinMapResolutionM || *res > autonomy::kMaxMapResolutionM || *speed_up < 0.0 || *swaps < 0 ||
      *max_seconds <= 0.0) {
    options.error("--res must be in [0.02, 0.5] m, --speed-up ≥ 0, --battery-swaps ≥ 0, --max-seconds > 0");
    return 2;
  }
  const std::string scenario_arg = resume ? resume->scenario : options.get("scenario");
  auto loaded = sim::load_scenario(sim::resolve_scenario(scenario_arg));
  if (!loaded.ok()) {
    std::fprintf(stderr, "%s\n", loaded.error().message.c_str());
    options.error("scenario '" + scenario_arg + "' is invalid (problems above)");
    return 2;
  }
  sim::Scenario scenario = std::move(loaded).value();
  const double resolution_m = resume ? resume->resolution_m : *res;
  if (resume) {
    scenario.seed = resume->seed;
  } else if (options.has("seed")) {
    const auto seed = options.get_int("seed");
    if (!seed || *seed < 0) {
      options.error("--seed must be a non-negative integer");
      return 2;
    }
    scenario.seed = static_cast<std::uint64_t>(*seed);
  }
  if (options.has("entry")) {
    // X,Y,Z[,YAW_DEG]: another hatch. Every sortie of this run starts and lands there.
    std::vector<double> v;
    const std::string text = options.get("entry");
    bool numbers = true;
    for (std::size_t at = 0; at <= text.size() && numbers;) {
      const std::size_t comma = std::min(text.find(',', at), text.size());
      const std::string item = text.substr(at, comma - at);
      char* end = nullptr;
      const double x = std::strtod(item.c_str(), &end);
      numbers = !item.empty() && end == item.c_str() + item.size() && std::isfinite(x);
      v.push_back(x);
      at = comma + 1;
    }
    if (!numbers || (v.size() != 3 && v.size() != 4)) {
      options.error("--entry '" + text + "': expected X,Y,Z or X,Y,Z,YAW_DEG (numbers, m and degrees)");
      return 2;
    }
    const Eigen::Vector3d entry(v[0], v[1], v[2]);
    if (const std::string why = scenario.start_problem(entry); !why.empty()) {
      options.error("--entry '" + text + "': " + why + " of scenario " + scenario.name);
      return 2;
    }
    scenario.mission.start_position_m = entry;
    scenario.mission.start_yaw_rad = v.size() == 4 ? v[3] * std::numbers::pi / 180.0 : 0.0;
  }
  const std::filesystem::path out_dir = std::filesystem::path(resume ? options.get("resume") : options.get("out"));
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    options.error(out_dir.string() + ": cannot create the output folder: " + ec.message());
    return 2;
  }
  const bool quiet = options.has("quiet");
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  const auto wall_start = std::chrono::steady_clock::now();

  if (!quiet)
    std::fprintf(stderr, "ballast-mission: %s — preparing the simulator and its ground truth…\n",
                 scenario.name.c_str());
  sitl::HarnessOptions harness_options;
  harness_options.map_resolution_m = resolution_m;
  harness_options.map_hold_after_returns =
      resume ? resume->map_hold_after_returns : static_cast<std::uint32_t>(*hold_returns);
  harness_options.simulator.imu = false;  // the lockstep stack uses the simulator's odometry
  harness_options.mapping_threads = static_cast<std::size_t>(*threads);
  auto harness = sitl::Harness::create(scenario, harness_options);
  if (!harness.ok()) {
    options.error(harness.error().message);
    return 2;
  }
  sitl::Harness& h = **harness;
  auto recorder = autonomy::MissionRecorder::open(out_dir, h.body_to_camera(), resume.has_value(),
                                                  quiet ? nullptr : stderr, terminal);
  if (!recorder.ok()) {
    options.error(recorder.error().message);
    return 2;
  }
  if ((*recorder)->skipped_rows() > 0) {
    std::fprintf(stderr,
                 "ballast-mission: %s: %llu row(s) of the earlier log (path.csv, events.jsonl) unreadable, skipped\n",
                 out_dir.string().c_str(), static_cast<unsigned long long>((*recorder)->skipped_rows()));
  }
  if (resume && !quiet) {
    std::fprintf(stderr,
                 "ballast-mission: resuming after sortie %u at %.1f s of flight; this run's log starts at %.0f s\n",
                 resume->sortie, resume->mission_time_s, ns_to_seconds((*recorder)->clock_offset_ns()));
  }
  (*recorder)->set_coverage_probe([&h] { return h.simulator().coverage().true_coverage(); });
  PacedRecorder paced(**recorder, options.has("realtime") ? 1.0 : *speed_up, h.simulator());
  autonomy::MissionConfig config;
  config.max_battery_swaps = static_cast<std::uint32_t>(*swaps);
  config.max_mission_seconds = *max_seconds;
  config.gvi_passes = resume ? resume->gvi_passes : static_cast<std::uint32_t>(*gvi_passes);
  auto runner = autonomy::MissionRunner::create(h, config, &paced);
  if (!runner.ok()) {
    options.error(runner.error().message);
    return 2;
  }
  double earlier_path_m = 0.0;
  if (resume) {
    std::vector<float> seen;
    auto c = autonomy::read_checkpoint(out_dir, &h.map(), &seen);
    if (!c.ok()) {
      options.error(c.error().message);
      return 2;
    }
    if (!h.restore_seen(seen) ||
        !(*runner)->restore(c->states, c->manholes_traversed, c->traversal_aborts, c->step_clears, c->path_guard_stops,
                            c->passages, c->compartment_seconds, c->sortie, seconds_to_ns(c->mission_time_s)) ||
        !(*runner)->restore_walls_without_manhole(c->walls_without_manhole) ||
        !(*runner)->restore_gvi_progress(c->gvi_flights, c->gvi_remainders, c->gvi_predicted_s_per_m2)) {
      options.error((out_dir / "checkpoint").string() + ": the checkpoint does not fit scenario " + scenario.name);
      return 2;
    }
    (*recorder)->continue_digest(c->digest);
    earlier_path_m = c->path_length_m;
  }
  (*runner)->set_checkpoint_hook([&] {
    autonomy::Checkpoint c;
    c.scenario = scenario_arg;
    c.seed = scenario.seed;
    c.resolution_m = resolution_m;
    c.gvi_passes = config.gvi_passes;
    c.map_hold_after_returns = harness_options.map_hold_after_returns;
    c.sortie = (*runner)->sortie();
    c.mission_time_s = ns_to_seconds((*runner)->mission_time_ns());
    c.path_length_m = earlier_path_m + h.simulator().path_length_m();
    c.digest = (*recorder)->digest().value();
    for (std::size_t i = 0; i < (*runner)->priors().size(); ++i) c.states.push_back((*runner)->modes().state(i));
    c.manholes_traversed = (*runner)->modes().manholes_traversed();
    c.traversal_aborts = (*runner)->traversal_aborts();
    c.step_clears = (*runner)->step_clears();
    c.path_guard_stops = (*runner)->path_guard_stops();
    c.passages = (*runner)->passages();
    c.compartment_seconds = (*runner)->compartment_seconds();
    c.walls_without_manhole = (*runner)->walls_without_manhole();
    c.gvi_flights = (*runner)->gvi_flights();
    c.gvi_remainders = (*runner)->gvi_remainders();
    c.gvi_predicted_s_per_m2 = (*runner)->gvi_predicted_s_per_m2();
    if (Status s = autonomy::write_checkpoint(out_dir, c, h.map(), h.simulator().seen_distance_m()); !s.ok()) {
      std::fprintf(stderr, "ballast-mission: checkpoint: %s\n", s.error().message.c_str());
    }
  });
  const auto fly_start = std::chrono::steady_clock::now();
  const autonomy::MissionOutcome outcome = (*runner)->run();
  const double fly_wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - fly_start).count();
  (*recorder)->finish_progress();

  // ── the report ──
  autonomy::MissionReport report;
  report.scenario = scenario.name;
  report.seed = scenario.seed;
  report.completed = outcome.completed;
  report.reason = outcome.reason;
  report.compartments_total = outcome.compartments_total;
  report.compartments_inspected = outcome.compartments_inspected;
  report.compartments_unreachable = outcome.compartments_unreachable;
  report.compartments_inspection_failed = outcome.compartments_inspection_failed;
  report.manholes_traversed = outcome.manholes_traversed;
  report.traversal_aborts = outcome.traversal_aborts;
  report.step_clears = outcome.step_clears;
  report.path_guard_stops = outcome.path_guard_stops;
  report.returned_home = outcome.returned_home;
  report.home_error_m = outcome.home_error_m;
  report.sorties = outcome.sorties;
  report.min_landing_battery_fraction = outcome.min_landing_battery_fraction;
  report.homing_flights_measured = outcome.homing_flights_measured;
  report.homing_max_overrun_s = outcome.homing_max_overrun_s;
  report.gvi = outcome.gvi;
  report.collisions = h.collisions();
  report.min_clearance_m = h.simulator().min_clearance_m();
  report.closest = h.simulator().closest_approach();
  report.closest.stamp_ns += (*recorder)->clock_offset_ns();  // on the log's clock (a resumed run's starts later)
  report.closest_mode = mission::to_string(paced.closest_mode());
  report.clearance_by_mode = paced.clearance_by_mode();
  report.seconds_by_mode = paced.seconds_by_mode();
  report.mission_time_s = ns_to_seconds(outcome.mission_time_ns);
  report.path_length_m = earlier_path_m + h.simulator().path_length_m();
  map::SurfaceFilter vc;
  if (!scenario.mission.inspect_floor) {
    double floor_max = -1e300;
    double floor_min = 1e300;
    for (const auto& p : (*runner)->priors()) {
      floor_max = std::max(floor_max, p.min_m.z());
      floor_min = std::min(floor_min, p.min_m.z());
    }
    vc.exclude_z_band(floor_min - 10.0, floor_max + 1.5 * resolution_m);
  }
  report.delta_max_m = scenario.mission.delta_max_m;
  report.map_resolution_m = resolution_m;
  report.gvi_passes = config.gvi_passes;
  report.map_hold_after_returns = harness_options.map_hold_after_returns;
  report.surface_all = map::compute_surface_metrics(h.map(), report.delta_max_m, vc);
  // V_C within the camera's reach: with the body centre at most at the height cap, the camera (its mount
  // height, its upper field edge) sees nothing within δ_max above this (plus half a voxel for voxel centres).
  report.reach_top_m = std::numeric_limits<double>::infinity();
  if (scenario.mission.max_flight_height_m < 1e6) {  // the scenario default 1e9 means no cap
    const sim::CameraModel camera(scenario.camera);  // the ground truth's inspectable set uses the same model
    const double up_rad = std::min(0.5 * std::numbers::pi, camera.pitch_up_rad + camera.half_vfov_rad);
    report.reach_top_m = scenario.mission.max_flight_height_m + camera.body_to_camera.position.z() +
                         report.delta_max_m * std::sin(up_rad) + 0.5 * resolution_m;
    vc.exclude_z_band(report.reach_top_m, 1e300);
  }
  report.surface = map::compute_surface_metrics(h.map(), report.delta_max_m, vc);
  const sim::CoverageReport truth = h.simulator().coverage();
  report.true_coverage = truth.true_coverage();
  report.inspectable_m2 = truth.vc_inspectable_m2;
  report.seen_inspectable_m2 = truth.vc_seen_inspectable_m2;
  report.trajectory_digest = (*recorder)->digest().hex();
  report.scans_integrated = h.scans_integrated();
  report.scans_dropped = h.scans_dropped();
  report.camera_frames = h.camera_frames_integrated();
  report.events = (*recorder)->events();
  report.passages = outcome.passages;
  report.compartment_ids = outcome.compartment_ids;
  report.compartments = autonomy::compartment_coverage(h.simulator());
  for (std::size_t c = 0; c < report.compartments.size(); ++c) {
    // The simulator's compartments and the blueprint's are the same list (the blueprint is derived from it).
    if (c < outcome.compartment_states.size())
      report.compartments[c].state = autonomy::compartment_state_name(outcome.compartment_states[c]);
    if (c < outcome.compartment_seconds.size()) report.compartments[c].seconds = outcome.compartment_seconds[c];
  }
  const rt::Executive& exec = h.executive();
  for (std::size_t t = 0; t < exec.task_count(); ++t) {
    const rt::TaskStatsSnapshot s = exec.task_stats(t);
    report.tasks.push_back({std::string(exec.task_name(t)), 1e-3 * static_cast<double>(s.exec_mean_ns()),
                            1e-3 * static_cast<double>(s.exec_max_ns), s.runs, s.overruns});
  }
  report.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  // This run's flight over this run's wall time (a resumed run flew only the part after its checkpoint).
  const double flown_here_s = report.mission_time_s - (resume ? resume->mission_time_s : 0.0);
  report.speed_up = fly_wall_s > 0.0 ? flown_here_s / fly_wall_s : 0.0;

  bool files_ok = true;
  write_or_warn(
      out_dir / "map.bt",
      [&](const std::filesystem::path& f) -> Status {
        std::ofstream o(f, std::ios::binary);
        return o ? map::write_octomap_binary(h.map(), o) : Status{Error{f.string() + ": cannot open for writing"}};
      },
      files_ok);
  write_or_warn(
      out_dir / "coverage.ot",
      [&](const std::filesystem::path& f) -> Status {
        std::ofstream o(f, std::ios::binary);
        return o ? map::write_coverage_octomap(h.map(), report.delta_max_m, o)
                 : Status{Error{f.string() + ": cannot open for writing"}};
      },
      files_ok);
  write_or_warn(
      out_dir / "coverage.ply",
      [&](const auto& f) { return autonomy::write_coverage_ply(f, h.map(), report.delta_max_m, vc); }, files_ok);
  write_or_warn(
      out_dir / "plan.png",
      [&](const auto& f) { return autonomy::write_mission_png(f, h.simulator(), (*recorder)->track(), report); },
      files_ok);
  report.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  write_or_warn(
      out_dir / "report.json", [&](const auto& f) { return autonomy::write_report_json(f, report); }, files_ok);
  write_or_warn(
      out_dir / "report.md", [&](const auto& f) { return autonomy::write_report_md(f, report); }, files_ok);

  std::printf(
      "%s: %s — %zu/%zu compartments, %u manholes, %s, %zu collisions, mission %.1f s, path %.1f m, "
      "true coverage %.2f %%, lambda_C %.2f %%, %.1fx real time, digest %s\n",
      scenario.name.c_str(), outcome.completed ? "completed" : outcome.reason.c_str(), report.compartments_inspected,
      report.compartments_total, report.manholes_traversed, report.returned_home ? "home" : "NOT home",
      report.collisions, report.mission_time_s, report.path_length_m, 100.0 * report.true_coverage,
      100.0 * report.surface.coverage_ratio, report.speed_up, report.trajectory_digest.c_str());
  std::printf("report: %s\n", (out_dir / "report.md").string().c_str());
  if (!outcome.completed) {
    std::fprintf(stderr, "ballast-mission: mission not completed: %s\n", outcome.reason.c_str());
    return 1;
  }
  return files_ok ? 0 : 1;
}
