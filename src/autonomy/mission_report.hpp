#pragma once
// The mission report (docs/mission.md "Report fields"): the numbers (report.json), the paper's Table I
// beside ours (report.md), the surface coloured by viewing distance (coverage.ply) and the top-down
// picture (plan.png).
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "autonomy/mission_log.hpp"
#include "autonomy/mission_runner.hpp"
#include "core/result.hpp"
#include "mission/map/metrics.hpp"
#include "mission/map/voxel_map.hpp"
#include "sim/simulator.hpp"

namespace ballast::autonomy {

struct CompartmentReport {
  std::string id;
  std::string state;
  double true_coverage = 0.0;  ///< ground truth, this compartment's inspectable V_C
  double inspectable_m2 = 0.0;
  double seconds = 0.0;  ///< simulated explore + inspect time
};

struct MissionReport {
  std::string scenario;
  std::uint64_t seed = 0;
  bool completed = false;
  std::string reason;
  std::size_t compartments_total = 0;
  std::size_t compartments_inspected = 0;
  std::size_t compartments_unreachable = 0;
  std::size_t compartments_inspection_failed = 0;
  std::uint32_t manholes_traversed = 0;
  std::uint32_t traversal_aborts = 0;
  std::uint32_t step_clears = 0;
  std::uint32_t path_guard_stops = 0;  ///< flights the path guard stopped (LiDAR returns in the body's way)
  bool returned_home = false;
  double home_error_m = 0.0;
  std::uint32_t sorties = 1;
  double min_landing_battery_fraction = 0.0;  ///< NaN: no landing at home in this run
  std::uint32_t homing_flights_measured = 0;  ///< flights home the battery started (this run)
  double homing_max_overrun_s = 0.0;          ///< the longest over its estimate (s, < 0 = all shorter; NaN: none)
  GviFlightTally gvi;                         ///< the GVI flights: cut, resumed, deferred, against their prediction
  std::size_t collisions = 0;
  double min_clearance_m = 0.0;
  /// Where and when min_clearance_m happened (this run's simulator) and the mode the robot was in then.
  sim::ClosestApproach closest;
  std::string closest_mode;
  /// The closest approach in each mode the robot flew in (mode name, m), in the modes' order.
  std::vector<std::pair<std::string, double>> clearance_by_mode;
  /// Simulated seconds in each mode (this run), in the modes' order: where the mission's time goes.
  std::vector<std::pair<std::string, double>> seconds_by_mode;
  double mission_time_s = 0.0;
  double path_length_m = 0.0;
  /// V_E,tot, S (mapped), S_C,tot, λ_C, ϱ from the robot's map, over V_C within the camera's reach: the
  /// chosen surfaces minus what lies above reach_top_m (no pose under the height cap sees it within δ_max).
  map::SurfaceMetrics surface;
  /// The same over every mapped V_C surface, above the reach too (λ_C without the height cap's exclusion).
  map::SurfaceMetrics surface_all;
  double reach_top_m = 0.0;  ///< +inf without a height cap
  double true_coverage = 0.0;
  double inspectable_m2 = 0.0;
  double seen_inspectable_m2 = 0.0;
  double delta_max_m = 0.0;
  double map_resolution_m = 0.0;
  std::uint32_t gvi_passes = 1;              ///< GVI plan-and-fly passes per compartment (--gvi-passes)
  std::uint32_t map_hold_after_returns = 0;  ///< map::MapConfig::hold_after_returns (--hold-returns; 0 = off)
  double wall_time_s = 0.0;
  double speed_up = 0.0;
  std::string trajectory_digest;
  std::uint64_t scans_integrated = 0;
  std::uint64_t scans_dropped = 0;
  std::uint64_t camera_frames = 0;
  std::uint64_t events = 0;
  std::vector<CompartmentReport> compartments;
  std::vector<Passage> passages;
  std::vector<std::string> compartment_ids;
  // Executive statistics of the lockstep tasks (µs).
  struct TaskTime {
    std::string name;
    double mean_us = 0.0;
    double max_us = 0.0;
    std::uint64_t runs = 0;
    std::uint64_t overruns = 0;
  };
  std::vector<TaskTime> tasks;
};

/// Ground-truth coverage of each compartment's inspectable V_C (samples whose free side is in it).
std::vector<CompartmentReport> compartment_coverage(const sim::Simulator& sim);

Status write_report_json(const std::filesystem::path& file, const MissionReport& report);
Status write_report_md(const std::filesystem::path& file, const MissionReport& report);
/// Occupied V_C voxels with a face on free space: x, y, z (voxel centre), red/green/blue by viewing distance
/// (green near … yellow at δ_max; red never seen within δ_max), view_distance (m, −1 = unseen): the voxel's own
/// or a free neighbour's, as λ_C counts them (map/metrics.hpp).
Status write_coverage_ply(const std::filesystem::path& file, const map::VoxelMap& map, double delta_max_m,
                          const map::SurfaceFilter& vc);
/// The plan with the flown path coloured by mode, the manholes traversed, compartments shaded by coverage.
Status write_mission_png(const std::filesystem::path& file, const sim::Simulator& sim,
                         const std::vector<TrackPoint>& track, const MissionReport& report);

}  // namespace ballast::autonomy
