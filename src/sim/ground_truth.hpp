#pragma once
// Ground truth for the inspection metrics (DESIGN §6, "known only in simulation"):
//  - surface samples of every label at a known density on the true faces (faces hidden inside other
//    pieces or outside the tank are dropped, so a sample is a bit of surface a camera could look at);
//  - the *inspectable* set: a sample is inspectable when some collision-free pose under the height
//    cap, at some heading, sees it within δ_max, unoccluded, inside the camera's frustum — the robot box
//    turned to that heading and the camera on its mount (WitnessSearch; before session 13 the yaw was
//    free with the box axis-aligned, `ground_truth.pose_yaw_step_deg: 0`). Computed once per scenario and
//    cached in a file keyed by a hash of the world and the parameters;
//  - the camera coverage actually flown: which samples the camera saw within δ_max (frustum and
//    occlusion against the true triangles), with the smallest viewing distance.
#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/result.hpp"
#include "sim/collision.hpp"
#include "sim/geometry.hpp"
#include "sim/ray_scene.hpp"
#include "sim/scenario.hpp"

namespace ballast::sim {

/// Samples are tested this far off their surface, on its free side (the ray must not start inside the face).
inline constexpr float kSurfaceOffsetM = 0.002f;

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

/// One way the ground truth sees a sample: a candidate pose of the robot's centre, the heading, and the camera.
struct Witness {
  Eigen::Vector3d body_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0;  ///< NaN with ground_truth.pose_yaw_step_deg 0 (the yaw free)
  Eigen::Vector3d camera_m = Eigen::Vector3d::Zero();
};

/// The inspectable set's search: its candidate poses (a `pose_grid_m` lattice over the scenario's bounds, inside a
/// compartment, the robot centre under the cap, the robot box `pose_clearance_m` clear of the world — turned to
/// each heading `pose_yaw_step_deg` apart, or axis-aligned with step 0) and its test of a sample from them (within
/// δ_max, facing it, unoccluded, inside the camera's frustum on its mount at that heading — or, with step 0, the
/// camera at the body origin with only the vertical field checked). Shared with diagnostics that ask from where
/// the ground truth sees a sample. Building it costs one clearance query per pose and box class.
class WitnessSearch {
 public:
  WitnessSearch(const Scenario& scenario, const RayScene& scene, const CollisionWorld& world);
  [[nodiscard]] std::size_t candidate_poses() const { return candidate_poses_; }
  /// Calls fn(const Witness&) for the views that see `s` — the nearest pose first, its headings in order — until fn
  /// returns false. Returns whether any view sees it.
  template <class Fn>
  bool for_each_witness(const SurfaceSample& s, Fn&& fn) const;

 private:
  [[nodiscard]] std::size_t index(const Eigen::Vector3i& c) const {
    return (static_cast<std::size_t>(c.z()) * static_cast<std::size_t>(dims_.y()) + static_cast<std::size_t>(c.y())) *
               static_cast<std::size_t>(dims_.x()) +
           static_cast<std::size_t>(c.x());
  }
  [[nodiscard]] Eigen::Vector3d centre(const Eigen::Vector3i& c) const {
    return min_ + grid_m_ * (c.cast<double>() + Eigen::Vector3d::Constant(0.5));
  }
  [[nodiscard]] bool sees(const Eigen::Vector3d& q, const Eigen::Vector3d& n, bool two_sided,
                          const Eigen::Vector3d& camera_m, const Eigen::Matrix3d* world_to_camera) const;

  const RayScene* scene_;
  CameraModel camera_;
  double delta_max_m_;
  double grid_m_;
  Eigen::Vector3d min_;
  Eigen::Vector3i dims_;
  bool headings_;
  int box_classes_;  ///< a heading's box is the same as the heading's half a turn on: masks per heading mod this
  double mount_reach_m_;
  std::vector<std::uint64_t> valid_;      ///< per pose: the box classes clear (bit j), 0 = not a candidate
  std::vector<Eigen::Vector3i> offsets_;  ///< pose offsets within reach, nearest first
  std::vector<double> yaw_rad_;
  std::vector<Eigen::Vector3d> mount_world_;      ///< per heading: camera position − body centre
  std::vector<Eigen::Matrix3d> world_to_camera_;  ///< per heading
  std::size_t candidate_poses_ = 0;
};

template <class Fn>
bool WitnessSearch::for_each_witness(const SurfaceSample& s, Fn&& fn) const {
  const Eigen::Vector3d n = s.normal.cast<double>();
  const Eigen::Vector3d q = s.position_m.cast<double>() + static_cast<double>(kSurfaceOffsetM) * n;
  Eigen::Vector3i cell;
  for (int k = 0; k < 3; ++k) cell[k] = static_cast<int>(std::floor((q[k] - min_[k]) / grid_m_));
  bool any = false;
  for (const Eigen::Vector3i& off : offsets_) {
    const Eigen::Vector3i c = cell + off;
    if ((c.array() < 0).any() || (c.array() >= dims_.array()).any()) continue;
    const std::uint64_t mask = valid_[index(c)];
    if (mask == 0) continue;
    const Eigen::Vector3d p = centre(c);
    if (!headings_) {
      if (!sees(q, n, s.two_sided, p, nullptr)) continue;
      any = true;
      if (!fn(Witness{p, std::numeric_limits<double>::quiet_NaN(), p})) return true;
      continue;
    }
    if ((q - p).norm() > delta_max_m_ + mount_reach_m_) continue;
    for (std::size_t j = 0; j < yaw_rad_.size(); ++j) {
      if (((mask >> (j % static_cast<std::size_t>(box_classes_))) & 1U) == 0) continue;
      const Eigen::Vector3d cam = p + mount_world_[j];
      if (!sees(q, n, s.two_sided, cam, &world_to_camera_[j])) continue;
      any = true;
      if (!fn(Witness{p, yaw_rad_[j], cam})) return true;
    }
  }
  return any;
}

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
