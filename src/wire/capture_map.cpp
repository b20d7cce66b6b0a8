#include "wire/capture_map.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "mission/map/octomap_io.hpp"
#include "mission/map/voxel_map.hpp"

namespace ballast::wire {

Result<std::vector<Pose>> load_pose_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return Error{path.string() + ": cannot open"};
  std::vector<Pose> poses;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream fields(line);
    std::vector<double> v;
    std::string word;
    while (fields >> word) {
      char* end = nullptr;
      const double x = std::strtod(word.c_str(), &end);
      if (end == word.c_str() || *end != '\0' || !std::isfinite(x)) {
        return Error{path.string() + ":" + std::to_string(line_no) + ": '" + word + "' is not a finite number"};
      }
      v.push_back(x);
    }
    if (v.empty()) continue;
    if (v.size() != 7) {
      return Error{path.string() + ":" + std::to_string(line_no) + ": expected 7 numbers 'x y z qw qx qy qz', got " +
                   std::to_string(v.size())};
    }
    Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
    const double norm = q.norm();
    if (std::abs(norm - 1.0) > 1e-3) {
      return Error{path.string() + ":" + std::to_string(line_no) + ": quaternion norm " + std::to_string(norm) +
                   " is not 1 (±0.001)"};
    }
    poses.push_back({Eigen::Vector3d(v[0], v[1], v[2]), q.normalized()});
  }
  if (poses.empty()) return Error{path.string() + ": no pose in the file"};
  return poses;
}

Result<CaptureMapSummary> map_ouster_pcap(const std::filesystem::path& pcap, const drivers::ouster::SensorInfo& info,
                                          const CaptureMapOptions& options, std::ostream& bt) {
  auto pose_of = [&](std::uint64_t frame) -> Pose {
    if (options.poses.empty()) return Pose{};
    return options.poses.size() == 1 ? options.poses[0]
                                     : options.poses[std::min<std::size_t>(frame, options.poses.size() - 1)];
  };
  CaptureMapSummary summary;
  // Pass 1: the bounds of the data.
  map::Aabb box{Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()),
                Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity())};
  std::uint64_t frame = 0;
  OusterCaptureHandlers bounds_handlers;
  bounds_handlers.on_frame = [&](const LidarScan& scan) {
    const Pose pose = pose_of(frame++);
    box.min_m = box.min_m.cwiseMin(pose.position);
    box.max_m = box.max_m.cwiseMax(pose.position);
    for (std::size_t i = 0; i < scan.size(); ++i) {
      const std::uint32_t r = scan.range_mm[i];
      if (r == 0 || r * 1e-3 > options.max_range_m) continue;
      const Eigen::Vector3d p = pose.transform(scan.points_sensor[i].cast<double>());
      box.min_m = box.min_m.cwiseMin(p);
      box.max_m = box.max_m.cwiseMax(p);
    }
  };
  auto first = decode_ouster_pcap(pcap, info, options.ports, bounds_handlers);
  if (!first.ok()) return first.error();
  summary.frames = frame;
  if (frame == 0) return Error{pcap.string() + ": no lidar frame in the capture"};
  if (frame > 1 && options.poses.size() > 1 && options.poses.size() != frame) {
    return Error{"the pose file has " + std::to_string(options.poses.size()) + " poses but the capture has " +
                 std::to_string(frame) + " frames"};
  }

  map::MapConfig config;
  config.bounds_world = box;
  config.resolution_m = options.resolution_m;
  config.max_range_m = options.max_range_m;
  config.min_range_m = options.min_range_m;
  config.max_points_per_scan = static_cast<std::size_t>(info.beams) * info.columns_per_frame;
  config.max_voxels = options.max_voxels;
  auto map = map::VoxelMap::create(config);
  if (!map.ok()) {
    return Error{"map of " + std::to_string(box.size_m().x()) + " × " + std::to_string(box.size_m().y()) + " × " +
                 std::to_string(box.size_m().z()) + " m at " + std::to_string(options.resolution_m) +
                 " m: " + map.error().message + " (use a coarser --res or a shorter --max-range)"};
  }
  // Pass 2: integrate, frame by frame, as the mapping task does.
  frame = 0;
  OusterCaptureHandlers map_handlers;
  map_handlers.on_frame = [&](const LidarScan& scan) {
    const map::ScanStats s = map->integrate_scan(scan, pose_of(frame++));
    if (s.ok()) {
      ++summary.frames_integrated;
      summary.returns_integrated += s.returns_integrated;
    } else {
      ++summary.frames_refused;
    }
  };
  auto second = decode_ouster_pcap(pcap, info, options.ports, map_handlers);
  if (!second.ok()) return second.error();
  summary.capture = second.value();
  for (map::VoxelIndex v = 0; v < map->voxel_count(); ++v) {
    const map::Occupancy o = map->occupancy(v);
    summary.occupied_voxels += o == map::Occupancy::kOccupied ? 1U : 0U;
    summary.free_voxels += o == map::Occupancy::kFree ? 1U : 0U;
  }
  summary.voxels = map->voxel_count();
  const map::Aabb lattice = map->grid().bounds();
  summary.bounds_min_m = lattice.min_m;
  summary.bounds_max_m = lattice.max_m;
  if (Status s = map::write_octomap_binary(*map, bt); !s.ok()) return s.error();
  return summary;
}

}  // namespace ballast::wire
