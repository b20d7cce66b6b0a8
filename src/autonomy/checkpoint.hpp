#pragma once
// Mission checkpoints (docs/mission.md "Resume"): after every compartment and at the end of every sortie
// the program writes DIR/checkpoint/ —
//   state.json   scenario, seed, resolution, sortie, the compartments' states, the manholes traversed (with
//                their through paths), the walls looked at without a manhole, each compartment's GVI flights and
//                the rest of one the battery cut, the fewest predicted GVI seconds per m² so far, time and path
//                flown so far, the trajectory digest so far
//   map.bin      the robot's map: every known voxel's log-odds, camera distance, return count and camera face
//                marks (format 2; format 1, without the face marks, is still read)
//   seen.bin     the simulator's ground truth of what the camera has seen (so true_coverage carries over)
// each written to a temporary name and renamed, so a crash leaves the previous checkpoint intact.
// `ballast-mission --resume DIR` reads them and flies a new sortie from home with a fresh battery.
#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "autonomy/mission_runner.hpp"
#include "core/result.hpp"
#include "mission/map/voxel_map.hpp"

namespace ballast::autonomy {

/// The map resolutions a mission runs at (ballast-mission's --res; a checkpoint's resolution_m is held to them too).
inline constexpr double kMinMapResolutionM = 0.02;
inline constexpr double kMaxMapResolutionM = 0.5;

struct Checkpoint {
  std::string scenario;  ///< as given to --scenario (a built-in name or a file path)
  std::uint64_t seed = 0;
  double resolution_m = 0.0;
  std::uint32_t gvi_passes = 1;              ///< --gvi-passes (absent before session 19: 1)
  std::uint32_t map_hold_after_returns = 0;  ///< --hold-returns (absent before session 19: 0)
  std::uint32_t sortie = 1;                  ///< sorties flown so far
  double mission_time_s = 0.0;
  double path_length_m = 0.0;
  std::uint64_t digest = 0;  ///< TrajectoryDigest::value() so far
  std::vector<mission::CompartmentState> states;
  std::uint32_t manholes_traversed = 0;
  std::uint32_t traversal_aborts = 0;
  std::uint32_t step_clears = 0;
  std::uint32_t path_guard_stops = 0;
  std::vector<Passage> passages;
  std::vector<double> compartment_seconds;
  /// [from, to] (compartment indices): walls looked at without a manhole confirmed (absent before 2026-12-22).
  std::vector<std::array<std::size_t, 2>> walls_without_manhole;
  /// Per compartment: GVI flights flown, and the rest of a GVI flight the battery cut (empty: none), which the
  /// next sortie resumes (absent before session 22: none).
  std::vector<std::uint32_t> gvi_flights;
  std::vector<mission::Path> gvi_remainders;
  /// MissionRunner::gvi_predicted_s_per_m2 (NaN: none yet; absent before session 24: none).
  double gvi_predicted_s_per_m2 = std::numeric_limits<double>::quiet_NaN();
};

/// "unvisited", "explored", "inspected", "unreachable" (the checkpoint's and the report's spelling).
const char* compartment_state_name(mission::CompartmentState state);

Status write_checkpoint(const std::filesystem::path& dir, const Checkpoint& checkpoint, const map::VoxelMap& map,
                        const std::vector<float>& seen_distance_m);
/// Reads DIR/checkpoint/state.json (and, when given, the map into `map`, which must have the saved lattice, and
/// the ground truth into `seen`). Errors name the file and what is wrong.
Result<Checkpoint> read_checkpoint(const std::filesystem::path& dir, map::VoxelMap* map, std::vector<float>* seen);

}  // namespace ballast::autonomy
