#pragma once
// Ground truth for the inspection metrics (DESIGN §6, "known only in simulation"):
//  - surface samples of every label at a known density on the true faces (faces hidden inside other
//    pieces or outside the tank are dropped, so a sample is a bit of surface a camera could look at);
//  - the *inspectable* set: a sample is inspectable when some collision-free pose under the height
//    cap sees it within δ_max, unoccluded, inside the camera's vertical field of view (the yaw is
//    free). Computed once per scenario and cached in a file keyed by a hash of the world and the
//    parameters;
//  - the camera coverage actually flown: which samples the camera saw within δ_max (frustum and
//    occlusion against the true triangles), with the smallest viewing distance.
#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/result.hpp"
#include "sim/collision.hpp"
#include "sim/geometry.hpp"
#include "sim/ray_scene.hpp"
#include "sim/scenario.hpp"

namespace ballast::sim {

struct SurfaceSample {
  Eigen::Vector3f position_m = Eigen::Vector3f::Zero();
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  ///< outward (towards the free space)
  float area_m2 = 0;                                 ///< the surface this sample stands for
  Label label = Label::kPlate;
  bool floor = false;
  bool two_sided = false;
  bool in_vc = false;  ///< part of the surfaces to inspect (mission.inspect_labels / inspect_floor)
};

/// Samples in a uniform grid (CSR), for neighbourhood queries without allocation.
class SurfaceSamples {
 public:
  static SurfaceSamples build(const Scenario& scenario, const WorldGeometry& geometry, const CollisionWorld& world);

  [[nodiscard]] const std::vector<SurfaceSample>& samples() const { return samples_; }
  [[nodiscard]] std::size_t size() const { return samples_.size(); }
  /// Calls fn(index) for every sample whose cell meets the box centre ± radius (a superset of the ball).
  template <class Fn>
  void for_each_near(const Eigen::Vector3d& centre, double radius, Fn&& fn) const {
    const Eigen::Vector3i lo = cell_of((centre.array() - radius).matrix());
    const Eigen::Vector3i hi = cell_of((centre.array() + radius).matrix());
    for (int z = lo.z(); z <= hi.z(); ++z)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int x = lo.x(); x <= hi.x(); ++x) {
          const std::size_t c = cell_index(x, y, z);
          for (std::uint32_t i = cell_start_[c]; i < cell_start_[c + 1]; ++i) fn(i);
        }
  }
  [[nodiscard]] double area_m2(Label label) const;
  [[nodiscard]] std::uint64_t hash() const;

 private:
  [[nodiscard]] Eigen::Vector3i cell_of(const Eigen::Vector3d& p) const;
  [[nodiscard]] std::size_t cell_index(int x, int y, int z) const {
    return (static_cast<std::size_t>(z) * static_cast<std::size_t>(dims_.y()) + static_cast<std::size_t>(y)) *
               static_cast<std::size_t>(dims_.x()) +
           static_cast<std::size_t>(x);
  }
  std::vector<SurfaceSample> samples_;
  std::vector<std::uint32_t> cell_start_;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  Eigen::Vector3i dims_ = Eigen::Vector3i::Ones();
  double cell_m_ = 0.5;
};

/// The camera's viewing geometry: pinhole frustum (hfov × vfov) pitched up by pitch_up_deg.
struct CameraModel {
  explicit CameraModel(const CameraSpec& spec);
  Pose body_to_camera;  ///< camera frame: x along the optical axis, y left, z up
  double tan_half_h = 0;
  double tan_half_v = 0;
  double pitch_up_rad = 0;
  double half_vfov_rad = 0;
  /// `d_camera` (a direction in the camera frame) lies inside the frustum.
  [[nodiscard]] bool in_frustum(const Eigen::Vector3d& d_camera) const {
    return d_camera.x() > 0 && std::abs(d_camera.y()) <= d_camera.x() * tan_half_h &&
           std::abs(d_camera.z()) <= d_camera.x() * tan_half_v;
  }
};

struct InspectableSet {
  std::vector<std::uint8_t> inspectable;  ///< per sample, 1 = inspectable
  std::size_t candidate_poses = 0;        ///< collision-free poses under the cap (0 when loaded)
  bool from_cache = false;
  std::filesystem::path cache_file;
};

/// The inspectable set, from `cache_dir` when a file with the same key exists, else computed and
/// written there (an empty `cache_dir` disables the cache).
Result<InspectableSet> inspectable_set(const Scenario& scenario, const WorldGeometry& geometry,
                                       const SurfaceSamples& samples, const RayScene& scene,
                                       const CollisionWorld& world, const std::filesystem::path& cache_dir);
/// The default cache folder: $BALLAST_CACHE_DIR, else <temp>/ballast-cache.
std::filesystem::path default_cache_dir();

struct LabelCoverage {
  double area_m2 = 0;              ///< all samples of the label
  double vc_area_m2 = 0;           ///< ... that belong to V_C
  double inspectable_m2 = 0;       ///< V_C and inspectable
  double seen_m2 = 0;              ///< V_C and seen within δ_max
  double seen_inspectable_m2 = 0;  ///< V_C, inspectable and seen
};

struct CoverageReport {
  std::array<LabelCoverage, kLabelCount> by_label{};
  double vc_area_m2 = 0;
  double vc_inspectable_m2 = 0;
  double vc_seen_inspectable_m2 = 0;
  /// Share of the inspectable V_C surface that was seen within δ_max (0 when nothing is inspectable).
  [[nodiscard]] double true_coverage() const {
    return vc_inspectable_m2 > 0 ? vc_seen_inspectable_m2 / vc_inspectable_m2 : 0.0;
  }
  /// Share of V_C that is inspectable at all.
  [[nodiscard]] double inspectable_share() const { return vc_area_m2 > 0 ? vc_inspectable_m2 / vc_area_m2 : 0.0; }
};

/// Report over `samples` of what is inspectable and what was seen (`min_distance_m` +inf = unseen;
/// an empty vector = nothing seen).
CoverageReport coverage_report(const SurfaceSamples& samples, const std::vector<std::uint8_t>& inspectable,
                               const std::vector<float>& min_distance_m);

class CoverageTracker {
 public:
  CoverageTracker(const SurfaceSamples& samples, const RayScene& scene, const CameraSpec& camera, double delta_max_m);
  /// Marks every sample the camera at `world_camera` sees within δ_max: inside the frustum, facing
  /// the camera, not occluded. Returns how many samples it saw closer than before. Allocation-free.
  std::size_t observe(const Pose& world_camera);
  [[nodiscard]] const std::vector<float>& min_distance_m() const { return min_distance_m_; }
  /// Restores what an earlier run had seen (a resumed mission); false when the size does not match.
  bool restore(const std::vector<float>& min_distance_m) {
    if (min_distance_m.size() != min_distance_m_.size()) return false;
    min_distance_m_ = min_distance_m;
    return true;
  }
  [[nodiscard]] const CameraModel& camera() const { return camera_; }

 private:
  const SurfaceSamples* samples_;
  const RayScene* scene_;
  CameraModel camera_;
  double delta_max_m_;
  std::vector<float> min_distance_m_;
};

}  // namespace ballast::sim
