// Fuzz target: importing an OctoMap .bt file as a prior map. OctoMap's own reader recurses without
// checks, so the import validates the tree structure first; a corrupt file must be refused, not crash.
#include <sstream>
#include <string>

#include "fuzz_target.hpp"
#include "mission/map/octomap_io.hpp"
#include "mission/map/voxel_map.hpp"

namespace {
ballast::map::VoxelMap& fuzz_map() {
  static ballast::map::VoxelMap map = [] {
    ballast::map::MapConfig config;
    config.bounds_world = {Eigen::Vector3d(-1, -1, -1), Eigen::Vector3d(1, 1, 1)};
    config.margin_m = 0.0;
    config.resolution_m = 0.1;
    return ballast::map::VoxelMap::create(config).value();
  }();
  return map;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  ballast::map::VoxelMap& map = fuzz_map();
  map.clear();
  (void)ballast::map::read_octomap_binary(in, map);
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  ballast::map::VoxelMap& map = fuzz_map();
  map.clear();
  // A few occupied and free voxels, exported with the map's own writer.
  for (ballast::map::VoxelIndex v = 0; v < map.voxel_count(); v += 37) map.set_log_odds(v, (v % 2) ? 2.0F : -1.0F);
  std::ostringstream out;
  (void)ballast::map::write_octomap_binary(map, out);
  const std::string s = out.str();
  return {std::vector<std::uint8_t>(s.begin(), s.end())};
}
