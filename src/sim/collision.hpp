#pragma once
// Distance between the robot box and the world: a uniform-grid broadphase over the pieces' bounds and
// the GJK distance algorithm (Gilbert, Johnson & Keerthi 1988; closest-point sub-steps after Ericson,
// "Real-Time Collision Detection", §5.1 and §9.5) between the oriented robot box and each convex piece
// (box, prism or triangle). Exact to ~1e-9 m for separated shapes; 0 when they touch or overlap.
// Queries are const and allocation-free.
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "sim/geometry.hpp"

namespace ballast::sim {

struct OrientedBox {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  ///< columns: the box axes in the world
  Eigen::Vector3d half_size = Eigen::Vector3d::Zero();
  [[nodiscard]] Aabb bounds() const;
};

/// GJK distance between convex hull of `vertices[0..count)` and `box`; writes the closest point on the
/// hull to `closest_on_hull` when non-null. Returns 0 when they intersect.
double convex_box_distance(const Eigen::Vector3d* vertices, std::size_t count, const OrientedBox& box,
                           Eigen::Vector3d* closest_on_hull = nullptr);

class CollisionWorld {
 public:
  /// Indexes `geometry`, which must outlive this object.
  explicit CollisionWorld(const WorldGeometry& geometry, double cell_m = 0.5);

  struct Query {
    double distance_m = 0;                                  ///< to the nearest piece, or `search_m` when none is closer
    std::uint32_t piece = kNone;                            ///< that piece, kNone when nothing within search_m
    Eigen::Vector3d point_world = Eigen::Vector3d::Zero();  ///< closest point on it
    static constexpr std::uint32_t kNone = 0xFFFFFFFFU;
  };
  /// The clearance of `box`: the distance to the nearest world piece within `search_m`.
  [[nodiscard]] Query nearest(const OrientedBox& box, double search_m) const;

  /// True when `p` lies strictly inside a closed piece (boxes and prisms; triangles have no inside).
  [[nodiscard]] bool inside_solid(const Eigen::Vector3d& p) const;

  [[nodiscard]] const WorldGeometry& geometry() const { return *geometry_; }

 private:
  [[nodiscard]] Eigen::Vector3i cell_of(const Eigen::Vector3d& p) const;
  const WorldGeometry* geometry_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double cell_m_ = 0.5;
  Eigen::Vector3i dims_ = Eigen::Vector3i::Ones();
  std::vector<std::uint32_t> cell_start_;
  std::vector<std::uint32_t> cell_items_;
};

}  // namespace ballast::sim
