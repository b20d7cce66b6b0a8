#pragma once
// Ray casting against the world's triangles with Intel Embree 3. The device is created with one
// build thread and no thread of its own, so the simulator stays single-threaded and deterministic
// (the BVH built from the same triangles is the same, and so is every hit).
#include <cstdint>
#include <limits>
#include <memory>

#include <Eigen/Core>

#include "core/result.hpp"
#include "sim/geometry.hpp"

namespace ballast::sim {

/// A batch of rays in structure-of-arrays form (the layout Embree packets want). Directions are
/// unit vectors; `count` rays are used. Sized once by reserve(); reusing it never allocates.
struct RayBatch {
  std::vector<float> ox, oy, oz, dx, dy, dz, tmax;
  std::size_t count = 0;
  void reserve(std::size_t n) {
    for (auto* v : {&ox, &oy, &oz, &dx, &dy, &dz, &tmax}) v->assign(n, 0.0f);
    count = 0;
  }
  void set(std::size_t i, const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float max_m) {
    ox[i] = origin.x();
    oy[i] = origin.y();
    oz[i] = origin.z();
    dx[i] = dir.x();
    dy[i] = dir.y();
    dz[i] = dir.z();
    tmax[i] = max_m;
  }
};

/// How a batch goes through Embree (the benchmark compares them; the LiDAR uses kPacket16).
enum class RayMode : std::uint8_t { kSingle, kPacket16, kStream };

inline constexpr std::uint32_t kNoHit = std::numeric_limits<std::uint32_t>::max();

class RayScene {
 public:
  /// Builds the BVH over every triangle of `geometry` (which must outlive nothing: it is copied).
  static Result<std::unique_ptr<RayScene>> create(const WorldGeometry& geometry);
  ~RayScene();
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  struct Hit {
    float distance_m = std::numeric_limits<float>::infinity();
    std::uint32_t triangle = kNoHit;  ///< index into WorldGeometry::triangles()
    [[nodiscard]] bool hit() const { return triangle != kNoHit; }
  };

  /// The first hit along origin + t·dir for t in [0, max_m]; `dir` need not be normalised
  /// (distance is then in units of |dir|).
  [[nodiscard]] Hit cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float max_m) const;
  /// True when anything lies on the segment origin + t·dir, t in [0, max_m].
  [[nodiscard]] bool occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float max_m) const;
  /// Casts every ray of `batch`; distance_m[i] = +inf and triangle[i] = kNoHit where nothing is hit.
  /// Arrays must hold batch.count entries. Does not allocate.
  void cast(const RayBatch& batch, float* distance_m, std::uint32_t* triangle, RayMode mode = RayMode::kPacket16) const;

  [[nodiscard]] std::size_t triangle_count() const { return triangle_count_; }

 private:
  RayScene() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t triangle_count_ = 0;
};

}  // namespace ballast::sim
