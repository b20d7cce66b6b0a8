#pragma once
// Γ_VE of one sensor pose: map::volume_gain's semantics exactly (the unique unknown voxels the rays see up to the
// ray set's range, rays passing free and unknown voxels and stopping at occupied ones, only voxels inside `region`
// counted), with one change: each ray is cut 10⁻³ voxel inside the lattice before it is walked.
//
// Why: map::make_grid_ray clips a ray that leaves the lattice at the lattice face, and when the quantised cut point
// also lies on a voxel face of another axis (e.g. a 45° ray), the walk's tie-break at the last step can take the
// clipped axis first and step one voxel outside the lattice — an out-of-bounds read of the state array and an
// out-of-bounds write into the VoxelSet (found with the ve benchmark: sim18 map at 0.05 m, a 45° gain ray from
// (2.789, 1.570, 2.061) m; reported to the map's owner). Cutting the ray inside the lattice first means the end
// point never lies on the lattice face, so the walk cannot leave it. Use map::volume_gain again once it is fixed.
#include <cstddef>

#include "core/geometry.hpp"
#include "mission/map/grid.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/sensor_models.hpp"
#include "mission/map/voxel_map.hpp"

namespace ballast::mission {

/// Fills `out` (cleared first) with the unique unknown voxels of `region` (all when null) the rays see from
/// `sensor_pose_world`; returns out.size(); 0 when the pose is outside the map. Never allocates.
/// Precondition: `out` was made for this map's voxel_count().
std::size_t unique_volume_gain(const map::VoxelMap& map, const map::LidarRays& rays, const Pose& sensor_pose_world,
                               map::VoxelSet& out, const map::IndexBox* region = nullptr);

}  // namespace ballast::mission
