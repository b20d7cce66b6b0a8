#pragma once
// The mapping task on real data: the frames of an Ouster capture integrated into the project's voxel map
// (mission/map VoxelMap, the same integrate_scan the flight program runs), written as an OctoMap binary
// tree (.bt) that octovis opens.
//
// Poses: the sensor at rest at the world origin (identity) unless a pose file gives one pose per frame.
// Map bounds: the box around every sensor origin and every return within max_range_m (world frame), plus
// the map's margin, so the map is as small as the data; a map over max_voxels is refused with the size it
// would need.
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <vector>

#include "core/geometry.hpp"
#include "core/result.hpp"
#include "drivers/ouster/ouster_metadata.hpp"
#include "wire/ouster_capture.hpp"

namespace ballast::wire {

/// Reads a pose file: one pose per line, `x y z qw qx qy qz` (metres, sensor frame → world frame, ENU),
/// `#` starts a comment. Line k is frame k of the capture; a file with a single pose applies it to every
/// frame. Errors name the file, the line and the reason.
Result<std::vector<Pose>> load_pose_file(const std::filesystem::path& path);

struct CaptureMapOptions {
  double resolution_m = 0.05;
  double max_range_m = 10.0;  ///< returns beyond carve free space to this range and mark nothing occupied
  double min_range_m = 0.0;
  std::size_t max_voxels = 60'000'000;  ///< 600 MB at 10 B per voxel
  std::vector<Pose> poses;              ///< empty: identity for every frame
  OusterPorts ports;
};

struct CaptureMapSummary {
  std::uint64_t frames = 0;
  std::uint64_t frames_integrated = 0;
  std::uint64_t frames_refused = 0;
  std::uint64_t returns_integrated = 0;
  std::uint64_t voxels = 0;
  std::uint64_t occupied_voxels = 0;
  std::uint64_t free_voxels = 0;
  Eigen::Vector3d bounds_min_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d bounds_max_m = Eigen::Vector3d::Zero();
  OusterCaptureSummary capture;
};

/// Decodes the capture twice (bounds, then integration) and writes the .bt stream to `bt`.
Result<CaptureMapSummary> map_ouster_pcap(const std::filesystem::path& pcap, const drivers::ouster::SensorInfo& info,
                                          const CaptureMapOptions& options, std::ostream& bt);

}  // namespace ballast::wire
