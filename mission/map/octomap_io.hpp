#pragma once
// OctoMap interchange (DESIGN §4: the map goes out as OctoMap binary, as octomap_msgs does). Streams only:
// callers open the files. The lattices coincide (grid.hpp), so a voxel of ours is one OcTree leaf of the same
// resolution: key = our global key + 2^15 (OcTreeBaseImpl::tree_max_val for depth 16).
//
// These functions build OctoMap trees and therefore allocate; they belong to start-up (priors) and to
// telemetry/logging, never to the mapping task's per-scan path.
#include <cstdint>
#include <iosfwd>
#include <memory>

#include <octomap/OcTree.h>

#include "core/result.hpp"
#include "mission/map/voxel_map.hpp"

namespace ballast::map {

/// An OcTree of the map's resolution and occupancy model holding every known voxel with its log-odds.
/// Fails when the map lies beyond OctoMap's key range (±2^15 voxels from the origin).
Result<std::unique_ptr<octomap::OcTree>> to_octree(const VoxelMap& map);

/// Writes the occupancy as a binary OcTree stream (.bt, OcTree::writeBinary): known voxels, maximum likelihood.
Status write_octomap_binary(const VoxelMap& map, std::ostream& out);

/// Writes a ColorOcTree stream (.ot, AbstractOcTree::write) that octovis opens: every known voxel with its
/// log-odds; occupied voxels coloured green when seen within `delta_max_m`, yellow when seen only from
/// farther, red when never seen — by their own mark or a free neighbour's, as λ_C counts them (metrics.hpp).
Status write_coverage_octomap(const VoxelMap& map, double delta_max_m, std::ostream& out);

struct PriorImportStats {
  double file_resolution_m = 0.0;
  std::uint64_t leaves = 0;          ///< leaves in the file
  std::uint64_t voxels_set = 0;      ///< map voxels given a prior value
  std::uint64_t leaves_outside = 0;  ///< leaves wholly outside the map (ignored)
};

/// Reads a binary OcTree stream (.bt) as a prior: every map voxel whose centre lies in a leaf takes the leaf's
/// log-odds (clamped to the map's model) and becomes known. The file's resolution must be equal to or coarser
/// than the map's. Fails, naming the reason, on a stream that is not a .bt OcTree or a finer resolution.
Result<PriorImportStats> read_octomap_binary(std::istream& in, VoxelMap& map);

/// How two maps compare on the voxels both know (the `agreement` of the map_insert benchmark).
struct OctreeComparison {
  std::uint64_t both_known = 0;
  std::uint64_t same_state = 0;   ///< of both_known, same free/occupied state
  std::uint64_t octree_only = 0;  ///< known to the tree, unknown to the map (inside the map)
  std::uint64_t map_only = 0;     ///< known to the map, unknown to the tree
  [[nodiscard]] double agreement() const {
    return both_known == 0 ? 0.0 : static_cast<double>(same_state) / static_cast<double>(both_known);
  }
};
/// Compares at the map's resolution; the tree must have the same resolution (leaves are expanded).
OctreeComparison compare_with_octree(const VoxelMap& map, const octomap::OcTree& tree);

}  // namespace ballast::map
