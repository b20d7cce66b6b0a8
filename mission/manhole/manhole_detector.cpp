#include "mission/manhole/manhole_detector.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <utility>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

namespace ballast::mission {

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny generator whose output is fixed by its definition, so
/// RANSAC draws the same samples on every platform and standard library.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, n) (n > 0); the modulo bias is below 2^-40 for the sizes used here.
  std::uint32_t below(std::uint32_t n) { return static_cast<std::uint32_t>(next() % n); }

 private:
  std::uint64_t state_;
};

/// A rigid transform as plain floats (row-major rotation), for the per-pixel loops.
struct RigidF {
  float r[9];
  float t[3];
  explicit RigidF(const Pose& pose) {
    const Eigen::Matrix3d m = pose.orientation.toRotationMatrix();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) r[3 * i + j] = static_cast<float>(m(i, j));
      t[i] = static_cast<float>(pose.position[i]);
    }
  }
  void apply(const Eigen::Vector3f& p, float out[3]) const {
    const float x = p.x(), y = p.y(), z = p.z();
    for (int i = 0; i < 3; ++i) out[i] = r[3 * i] * x + r[3 * i + 1] * y + r[3 * i + 2] * z + t[i];
  }
  void rotate(const Eigen::Vector3f& d, float out[3]) const {
    const float x = d.x(), y = d.y(), z = d.z();
    for (int i = 0; i < 3; ++i) out[i] = r[3 * i] * x + r[3 * i + 1] * y + r[3 * i + 2] * z;
  }
};

inline float dot3(const float a[3], const float b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void to_floats(const Eigen::Vector3d& v, float out[3]) {
  for (int i = 0; i < 3; ++i) out[i] = static_cast<float>(v[i]);
}

/// Inside a rounded rectangle centred at the origin with half sizes (hw, hh) and corner radius r.
bool inside_rounded_rect(double du, double dv, double hw, double hh, double r) {
  const double adu = std::abs(du);
  const double adv = std::abs(dv);
  if (adu > hw || adv > hh) return false;
  const double ex = adu - (hw - r);
  const double ey = adv - (hh - r);
  if (ex > 0.0 && ey > 0.0) return ex * ex + ey * ey <= r * r;
  return true;
}

Error param_error(const char* field, const std::string& why) {
  return Error{std::string("manhole detector parameter ") + field + ": " + why};
}

}  // namespace

const char* to_string(DetectionStatus status) {
  switch (status) {
    case DetectionStatus::kOk:
      return "ok";
    case DetectionStatus::kScanShapeMismatch:
      return "scan shape differs from the ray table";
    case DetectionStatus::kBadInput:
      return "bad input (non-finite pose or no shared wall in the hint)";
    case DetectionStatus::kNoWall:
      return "no wall plane near the expected wall";
  }
  return "unknown";
}

Status ManholeDetectorParams::validate() const {
  struct Positive {
    const char* name;
    double value;
  };
  const Positive positives[] = {
      {"wall_search_half_depth_m", wall_search_half_depth_m},
      {"plane_inlier_m", plane_inlier_m},
      {"wall_tolerance_m", wall_tolerance_m},
      {"min_width_m", min_width_m},
      {"min_height_m", min_height_m},
      {"empty_depth_m", empty_depth_m},
  };
  for (const auto& p : positives) {
    if (!std::isfinite(p.value) || p.value <= 0.0) return param_error(p.name, "must be a finite value > 0");
  }
  struct NonNegative {
    const char* name;
    double value;
  };
  const NonNegative non_negatives[] = {
      {"wall_region_margin_m", wall_region_margin_m},       {"min_range_m", min_range_m},
      {"front_check_depth_m", front_check_depth_m},         {"box_margin_m", box_margin_m},
      {"assumed_corner_radius_m", assumed_corner_radius_m},
  };
  for (const auto& p : non_negatives) {
    if (!std::isfinite(p.value) || p.value < 0.0) return param_error(p.name, "must be a finite value >= 0");
  }
  if (!(max_wall_tilt_deg > 0.0 && max_wall_tilt_deg < 60.0))
    return param_error("max_wall_tilt_deg", "must be in (0, 60)");
  if (!(max_incidence_deg > 0.0 && max_incidence_deg < 90.0))
    return param_error("max_incidence_deg", "must be in (0, 90)");
  if (ransac_iterations == 0) return param_error("ransac_iterations", "must be > 0");
  if (ransac_max_points < 3) return param_error("ransac_max_points", "must be >= 3");
  if (min_wall_inliers < 3) return param_error("min_wall_inliers", "must be >= 3");
  if (min_open_pixels == 0) return param_error("min_open_pixels", "must be > 0");
  if (!(min_wall_boundary_fraction >= 0.0 && min_wall_boundary_fraction <= 1.0)) {
    return param_error("min_wall_boundary_fraction", "must be in [0, 1]");
  }
  if (!(edge_band_fraction > 0.0 && edge_band_fraction <= 1.0))
    return param_error("edge_band_fraction", "must be in (0, 1]");
  if (!(max_blocking_fraction >= 0.0 && max_blocking_fraction <= 1.0)) {
    return param_error("max_blocking_fraction", "must be in [0, 1]");
  }
  if (!(std::isfinite(max_width_m) && max_width_m > min_width_m))
    return param_error("max_width_m", "must exceed min_width_m");
  if (!(std::isfinite(max_height_m) && max_height_m > min_height_m)) {
    return param_error("max_height_m", "must exceed min_height_m");
  }
  if (2.0 * box_margin_m >= min_width_m || 2.0 * box_margin_m >= min_height_m) {
    return param_error("box_margin_m", "twice the margin must be below min_width_m and min_height_m");
  }
  if (wall_tolerance_m >= empty_depth_m) return param_error("wall_tolerance_m", "must be below empty_depth_m");
  if (max_candidates == 0) return param_error("max_candidates", "must be > 0");
  return {};
}

struct ManholeDetector::ExpectedWall {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  ///< world axis, into the next compartment
  Eigen::Vector3d width_axis = Eigen::Vector3d::UnitY();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  ///< middle of the shared face, on the expected wall
  double offset_m = 0.0;                             ///< normal · x of the expected wall
  double half_width_m = 0.0;                         ///< half the shared face, sideways
  double half_height_m = 0.0;                        ///< half the union of the boxes, vertically
};

ManholeDetector::ManholeDetector(LidarRayTable rays, const ManholeDetectorParams& params)
    : rays_(std::move(rays)), params_(params) {
  assert(params_.validate().ok());
  const std::size_t n = rays_.size();
  slab_points_.resize(n, Point3{0.0F, 0.0F, 0.0F});
  class_.resize(n, PixelClass::kNotViewed);
  plane_uv_.resize(n, PlaneUv{0.0F, 0.0F});
  label_.resize(n, -1);
  queue_.resize(n, 0);
  box_points_uv_.resize(n, PlaneUv{0.0F, 0.0F});
  row_min_.resize(rays_.rings(), kNone);
  row_max_.resize(rays_.rings(), kNone);
  col_min_.resize(rays_.columns(), kNone);
  col_max_.resize(rays_.columns(), kNone);
  touched_columns_.resize(rays_.columns(), 0);
  edge_left_.resize(rays_.rings());
  edge_right_.resize(rays_.rings());
  edge_bottom_.resize(rays_.columns());
  edge_top_.resize(rays_.columns());
  midpoints_.resize(std::max<std::size_t>(rays_.rings(), rays_.columns()));
  candidates_.resize(params_.max_candidates);
}

bool ManholeDetector::expected_wall(const WallHint& hint, ExpectedWall& out) const {
  const CompartmentPrior& cur = hint.current;
  const CompartmentPrior& nxt = hint.next;
  if (!cur.centre_enu.allFinite() || !nxt.centre_enu.allFinite() || !cur.size_m.allFinite() ||
      !nxt.size_m.allFinite() || (cur.size_m.array() <= 0.0).any() || (nxt.size_m.array() <= 0.0).any()) {
    return false;
  }
  const Eigen::Vector3d delta = nxt.centre_enu - cur.centre_enu;
  // The wall is perpendicular to the axis along which the compartments follow each other.
  const int axis = std::abs(delta.x()) >= std::abs(delta.y()) ? 0 : 1;
  const int side = 1 - axis;
  const double sign = delta[axis] >= 0.0 ? 1.0 : -1.0;
  if (delta[axis] == 0.0) return false;
  out.normal = Eigen::Vector3d::Zero();
  out.normal[axis] = sign;
  out.width_axis = Eigen::Vector3d::UnitZ().cross(out.normal);
  const double current_face = sign * cur.centre_enu[axis] + 0.5 * cur.size_m[axis];
  const double next_face = sign * nxt.centre_enu[axis] - 0.5 * nxt.size_m[axis];
  out.offset_m = 0.5 * (current_face + next_face);
  const double side_lo =
      std::max(cur.centre_enu[side] - 0.5 * cur.size_m[side], nxt.centre_enu[side] - 0.5 * nxt.size_m[side]);
  const double side_hi =
      std::min(cur.centre_enu[side] + 0.5 * cur.size_m[side], nxt.centre_enu[side] + 0.5 * nxt.size_m[side]);
  if (side_hi <= side_lo) return false;  // the boxes share no wall (diagonal neighbours)
  const double z_lo = std::min(cur.centre_enu.z() - 0.5 * cur.size_m.z(), nxt.centre_enu.z() - 0.5 * nxt.size_m.z());
  const double z_hi = std::max(cur.centre_enu.z() + 0.5 * cur.size_m.z(), nxt.centre_enu.z() + 0.5 * nxt.size_m.z());
  out.centre = Eigen::Vector3d::Zero();
  out.centre[axis] = sign * out.offset_m;
  out.centre[side] = 0.5 * (side_lo + side_hi);
  out.centre.z() = 0.5 * (z_lo + z_hi);
  out.half_width_m = 0.5 * (side_hi - side_lo);
  out.half_height_m = 0.5 * (z_hi - z_lo);
  return true;
}

const DetectionReport& ManholeDetector::detect(const LidarScan& scan, const Pose& world_from_sensor,
                                               const WallHint& hint) {
  ++scans_processed_;
  report_ = DetectionReport{};
  candidate_count_ = 0;
  const std::size_t n = rays_.size();
  if (scan.rings != rays_.rings() || scan.columns != rays_.columns() || scan.points_sensor.size() != n ||
      scan.range_mm.size() != n) {
    report_.status = DetectionStatus::kScanShapeMismatch;
    ++rejected_scans_;
    return report_;
  }
  ExpectedWall expected;
  if (!world_from_sensor.position.allFinite() || !world_from_sensor.orientation.coeffs().allFinite() ||
      std::abs(world_from_sensor.orientation.norm() - 1.0) > 1e-3 || !expected_wall(hint, expected)) {
    report_.status = DetectionStatus::kBadInput;
    ++rejected_scans_;
    return report_;
  }

  // Returns in the slab around the expected wall feed RANSAC.
  const RigidF world_from_sensor_f(world_from_sensor);
  float n0[3], u0[3], c0[3];
  to_floats(expected.normal, n0);
  to_floats(expected.width_axis, u0);
  to_floats(expected.centre, c0);
  const auto half_depth = static_cast<float>(params_.wall_search_half_depth_m);
  const auto half_u = static_cast<float>(expected.half_width_m + params_.wall_region_margin_m);
  const auto half_v = static_cast<float>(expected.half_height_m + params_.wall_region_margin_m);
  slab_count_ = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (scan.range_mm[i] == 0) continue;
    const Eigen::Vector3f& p_sensor = scan.points_sensor[i];
    if (!std::isfinite(p_sensor.x()) || !std::isfinite(p_sensor.y()) || !std::isfinite(p_sensor.z())) continue;
    float p[3];
    world_from_sensor_f.apply(p_sensor, p);
    const float rel[3] = {p[0] - c0[0], p[1] - c0[1], p[2] - c0[2]};
    if (std::abs(dot3(n0, rel)) <= half_depth && std::abs(dot3(u0, rel)) <= half_u && std::abs(rel[2]) <= half_v) {
      slab_points_[slab_count_++] = Point3{p[0], p[1], p[2]};
    }
  }
  if (!fit_wall(expected)) {
    report_.status = DetectionStatus::kNoWall;
    return report_;
  }
  const WallPlane& wall = report_.wall;
  plane_origin_ = expected.centre - (wall.normal_enu.dot(expected.centre) - wall.offset_m) * wall.normal_enu;
  report_.wall.origin_enu = plane_origin_;
  region_min_uv_ = Eigen::Vector2d(-(expected.half_width_m + params_.wall_region_margin_m),
                                   -(expected.half_height_m + params_.wall_region_margin_m));
  region_max_uv_ = -region_min_uv_;

  classify(scan, world_from_sensor);
  find_openings();
  report_.status = DetectionStatus::kOk;
  report_.candidates = std::span<const OpeningCandidate>(candidates_.data(), candidate_count_);
  return report_;
}

bool ManholeDetector::fit_wall(const ExpectedWall& expected) {
  const std::uint32_t count = slab_count_;
  if (count < params_.min_wall_inliers) return false;
  float n0[3];
  to_floats(expected.normal, n0);
  const auto cos_tilt = static_cast<float>(std::cos(deg_to_rad(params_.max_wall_tilt_deg)));
  const auto inlier = static_cast<float>(params_.plane_inlier_m);
  const std::uint32_t stride =
      std::max<std::uint32_t>(1, (count + params_.ransac_max_points - 1) / params_.ransac_max_points);
  const Point3* points = slab_points_.data();

  SplitMix64 rng(params_.seed);
  std::uint32_t best_score = 0;
  float best_normal[3] = {n0[0], n0[1], n0[2]};
  float best_offset = 0.0F;
  for (std::uint32_t it = 0; it < params_.ransac_iterations; ++it) {
    const Point3& a = points[rng.below(count)];
    const Point3& b = points[rng.below(count)];
    const Point3& c = points[rng.below(count)];
    const float ab[3] = {b.x - a.x, b.y - a.y, b.z - a.z};
    const float ac[3] = {c.x - a.x, c.y - a.y, c.z - a.z};
    float normal[3] = {ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2], ab[0] * ac[1] - ab[1] * ac[0]};
    const float norm = std::sqrt(dot3(normal, normal));
    if (!(norm > 1e-6F)) continue;  // repeated or collinear sample
    const float sign = dot3(normal, n0) < 0.0F ? -1.0F / norm : 1.0F / norm;
    for (float& x : normal) x *= sign;
    if (dot3(normal, n0) < cos_tilt) continue;
    const float offset = normal[0] * a.x + normal[1] * a.y + normal[2] * a.z;
    std::uint32_t score = 0;
    for (std::uint32_t i = 0; i < count; i += stride) {
      const Point3& p = points[i];
      if (std::abs(normal[0] * p.x + normal[1] * p.y + normal[2] * p.z - offset) <= inlier) ++score;
    }
    if (score > best_score) {
      best_score = score;
      for (int k = 0; k < 3; ++k) best_normal[k] = normal[k];
      best_offset = offset;
    }
  }
  if (best_score == 0) return false;

  // Least-squares refinement on every slab return within the inlier distance (twice: the first pass
  // can pull in a few points that the refined plane no longer holds), then the final inlier count.
  Eigen::Vector3d normal(best_normal[0], best_normal[1], best_normal[2]);
  double offset = best_offset;
  std::uint32_t inliers = 0;
  double rms = 0.0;
  for (int pass = 0; pass < 3; ++pass) {
    const double nx = normal.x(), ny = normal.y(), nz = normal.z();
    double s[3] = {0.0, 0.0, 0.0};
    double ss[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};  // xx xy xz yy yz zz
    std::uint32_t k = 0;
    double sq = 0.0;
    for (std::uint32_t i = 0; i < count; ++i) {
      const double x = points[i].x, y = points[i].y, z = points[i].z;
      const double d = nx * x + ny * y + nz * z - offset;
      if (std::abs(d) > params_.plane_inlier_m) continue;
      s[0] += x, s[1] += y, s[2] += z;
      ss[0] += x * x, ss[1] += x * y, ss[2] += x * z, ss[3] += y * y, ss[4] += y * z, ss[5] += z * z;
      sq += d * d;
      ++k;
    }
    inliers = k;
    rms = k > 0 ? std::sqrt(sq / k) : 0.0;
    if (k < params_.min_wall_inliers) return false;
    if (pass == 2) break;
    const Eigen::Vector3d mean = Eigen::Vector3d(s[0], s[1], s[2]) / k;
    Eigen::Matrix3d covariance;
    covariance << ss[0], ss[1], ss[2], ss[1], ss[3], ss[4], ss[2], ss[4], ss[5];
    covariance = covariance / k - mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(covariance);
    Eigen::Vector3d refined = eigen.eigenvectors().col(0);  // eigenvalues ascending: least spread
    if (refined.dot(expected.normal) < 0.0) refined = -refined;
    if (refined.dot(expected.normal) < std::cos(deg_to_rad(params_.max_wall_tilt_deg))) return false;
    normal = refined.normalized();
    offset = normal.dot(mean);
  }
  WallPlane& wall = report_.wall;
  wall.normal_enu = normal;
  wall.offset_m = offset;
  wall.width_axis_enu = Eigen::Vector3d::UnitZ().cross(normal).normalized();
  wall.height_axis_enu = normal.cross(wall.width_axis_enu);
  wall.inliers = inliers;
  wall.rms_m = rms;
  return true;
}

void ManholeDetector::classify(const LidarScan& scan, const Pose& world_from_sensor) {
  const RigidF world_from_sensor_f(world_from_sensor);
  const WallPlane& wall = report_.wall;
  float normal[3], eu[3], ev[3], origin[3];
  to_floats(wall.normal_enu, normal);
  to_floats(wall.width_axis_enu, eu);
  to_floats(wall.height_axis_enu, ev);
  to_floats(plane_origin_, origin);
  const auto offset = static_cast<float>(wall.offset_m);
  const auto cos_incidence = static_cast<float>(std::cos(deg_to_rad(params_.max_incidence_deg)));
  const auto min_range = static_cast<float>(params_.min_range_m);
  const auto tolerance = static_cast<float>(params_.wall_tolerance_m);
  const auto front_depth = static_cast<float>(params_.front_check_depth_m);
  const auto empty_depth = static_cast<float>(params_.empty_depth_m);
  const auto u_lo = static_cast<float>(region_min_uv_.x());
  const auto v_lo = static_cast<float>(region_min_uv_.y());
  const auto u_hi = static_cast<float>(region_max_uv_.x());
  const auto v_hi = static_cast<float>(region_max_uv_.y());
  const std::size_t rings = rays_.rings();
  const std::size_t columns = rays_.columns();
  box_point_count_ = 0;

  for (std::size_t r = 0; r < rings; ++r) {
    for (std::size_t c = 0; c < columns; ++c) {
      const std::size_t raw = r * columns + c;
      const std::size_t pixel = r * columns + rays_.destaggered_column(r, c);
      const Eigen::Vector3f& p_sensor = scan.points_sensor[raw];
      const bool has_return = scan.range_mm[raw] != 0 && std::isfinite(p_sensor.x()) && std::isfinite(p_sensor.y()) &&
                              std::isfinite(p_sensor.z());
      float distance = 0.0F;
      float p_rel[3] = {0.0F, 0.0F, 0.0F};
      if (has_return) {
        float p[3];
        world_from_sensor_f.apply(p_sensor, p);
        distance = dot3(normal, p) - offset;
        for (int k = 0; k < 3; ++k) p_rel[k] = p[k] - origin[k];
        if (distance >= -front_depth && distance <= empty_depth) {
          box_points_uv_[box_point_count_++] = PlaneUv{dot3(eu, p_rel), dot3(ev, p_rel)};
        }
      }
      float o[3], d[3];
      world_from_sensor_f.apply(rays_.origin_sensor(raw), o);
      world_from_sensor_f.rotate(rays_.direction_sensor(raw), d);
      const float facing = dot3(normal, d);
      if (facing < cos_incidence) {
        class_[pixel] = PixelClass::kNotViewed;
        continue;
      }
      const float t_plane = (offset - dot3(normal, o)) / facing;
      if (t_plane < min_range) {
        class_[pixel] = PixelClass::kNotViewed;
        continue;
      }
      float rel[3];
      for (int k = 0; k < 3; ++k) rel[k] = o[k] + t_plane * d[k] - origin[k];
      const PlaneUv uv{dot3(eu, rel), dot3(ev, rel)};
      plane_uv_[pixel] = uv;
      if (uv.u < u_lo || uv.u > u_hi || uv.v < v_lo || uv.v > v_hi) {
        class_[pixel] = PixelClass::kOutside;
      } else if (!has_return || distance > tolerance) {
        class_[pixel] = PixelClass::kThrough;  // no return, or a return beyond the wall: the ray went through
      } else if (distance < -tolerance) {
        class_[pixel] = PixelClass::kFront;
      } else {
        class_[pixel] = PixelClass::kWall;
        plane_uv_[pixel] = PlaneUv{dot3(eu, p_rel), dot3(ev, p_rel)};
      }
    }
  }
}

void ManholeDetector::find_openings() {
  const std::size_t n = rays_.size();
  const auto columns = static_cast<std::uint32_t>(rays_.columns());
  const auto rings = static_cast<std::uint32_t>(rays_.rings());
  std::fill(label_.begin(), label_.end(), -1);
  std::uint32_t tail = 0;
  std::int32_t next_label = 0;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (class_[seed] != PixelClass::kThrough || label_[seed] >= 0) continue;
    const std::int32_t label = next_label++;
    const std::uint32_t begin = tail;
    label_[seed] = label;
    queue_[tail++] = static_cast<std::uint32_t>(seed);
    // Breadth-first flood over 4-neighbours; columns wrap (the image is a full turn), rings do not.
    for (std::uint32_t head = begin; head < tail; ++head) {
      const std::uint32_t p = queue_[head];
      const std::uint32_t ring = p / columns;
      const std::uint32_t col = p % columns;
      std::uint32_t neighbours[4];
      std::uint32_t count = 0;
      neighbours[count++] = ring * columns + (col + 1) % columns;
      neighbours[count++] = ring * columns + (col + columns - 1) % columns;
      if (ring > 0) neighbours[count++] = p - columns;
      if (ring + 1 < rings) neighbours[count++] = p + columns;
      for (std::uint32_t k = 0; k < count; ++k) {
        const std::uint32_t q = neighbours[k];
        if (class_[q] == PixelClass::kThrough && label_[q] < 0) {
          label_[q] = label;
          queue_[tail++] = q;
        }
      }
    }
    ++report_.components;
    measure_component(begin, tail, label);
  }
}

void ManholeDetector::measure_component(std::size_t begin, std::size_t end, std::int32_t label) {
  const std::size_t pixel_count = end - begin;
  if (pixel_count < params_.min_open_pixels) {
    ++report_.rejected_small;
    return;
  }
  const auto columns = static_cast<std::uint32_t>(rays_.columns());
  const auto rings = static_cast<std::uint32_t>(rays_.rings());
  std::fill(row_min_.begin(), row_min_.end(), kNone);
  std::fill(row_max_.begin(), row_max_.end(), kNone);
  std::size_t touched = 0;
  float u_min = std::numeric_limits<float>::max();
  float u_max = std::numeric_limits<float>::lowest();
  float v_min = u_min;
  float v_max = u_max;

  // Closed: no pixel of the component borders the top/bottom of the image, an unused ray or the outside
  // of the searched wall. Then find each row's and column's extreme pixels.
  for (std::size_t k = begin; k < end; ++k) {
    const std::uint32_t p = queue_[k];
    const std::uint32_t ring = p / columns;
    const std::uint32_t col = p % columns;
    if (ring == 0 || ring + 1 == rings) {
      ++report_.rejected_not_closed;
      return;
    }
    const std::uint32_t neighbours[4] = {ring * columns + (col + 1) % columns,
                                         ring * columns + (col + columns - 1) % columns, p - columns, p + columns};
    for (const std::uint32_t q : neighbours) {
      if (class_[q] == PixelClass::kOutside || class_[q] == PixelClass::kNotViewed) {
        ++report_.rejected_not_closed;
        return;
      }
    }
  }
  for (std::size_t k = begin; k < end; ++k) {
    const std::uint32_t p = queue_[k];
    const std::uint32_t ring = p / columns;
    const std::uint32_t col = p % columns;
    const PlaneUv& uv = plane_uv_[p];
    u_min = std::min(u_min, uv.u);
    u_max = std::max(u_max, uv.u);
    v_min = std::min(v_min, uv.v);
    v_max = std::max(v_max, uv.v);
    if (row_min_[ring] == kNone || uv.u < plane_uv_[row_min_[ring]].u) row_min_[ring] = p;
    if (row_max_[ring] == kNone || uv.u > plane_uv_[row_max_[ring]].u) row_max_[ring] = p;
    if (col_min_[col] == kNone) {
      touched_columns_[touched++] = static_cast<std::uint16_t>(col);
      col_min_[col] = p;
      col_max_[col] = p;
    } else {
      if (uv.v < plane_uv_[col_min_[col]].v) col_min_[col] = p;
      if (uv.v > plane_uv_[col_max_[col]].v) col_max_[col] = p;
    }
  }

  // Edge samples: the extreme pixel of a row (column) and the wall pixel beyond it. Only rows within the
  // central band of the height (columns within the central band of the width) are used, so that rounded
  // corners do not pull the edges inwards.
  const float u_mid = 0.5F * (u_min + u_max);
  const float v_mid = 0.5F * (v_min + v_max);
  const auto band = static_cast<float>(params_.edge_band_fraction);
  const float u_band = band * 0.5F * (u_max - u_min);
  const float v_band = band * 0.5F * (v_max - v_min);
  std::size_t n_left = 0, n_right = 0, n_bottom = 0, n_top = 0;
  std::size_t ends_total = 0, ends_wall = 0;
  auto wall_beyond = [&](std::uint32_t p, std::uint32_t q, int axis, bool upwards, EdgeSample& out) {
    if (label_[q] == label || class_[q] != PixelClass::kWall) return false;
    const float open = axis == 0 ? plane_uv_[p].u : plane_uv_[p].v;
    const float wall = axis == 0 ? plane_uv_[q].u : plane_uv_[q].v;
    if (upwards ? !(wall > open) : !(wall < open)) return false;
    out = EdgeSample{open, wall};
    return true;
  };
  for (std::uint32_t ring = 0; ring < rings; ++ring) {
    if (row_min_[ring] == kNone) continue;
    const std::uint32_t lo = row_min_[ring];
    const std::uint32_t hi = row_max_[ring];
    const std::uint32_t lo_col = lo % columns;
    const std::uint32_t hi_col = hi % columns;
    EdgeSample sample{};
    bool left = false;
    for (const std::uint32_t q :
         {ring * columns + (lo_col + 1) % columns, ring * columns + (lo_col + columns - 1) % columns}) {
      if (!left && wall_beyond(lo, q, 0, false, sample)) left = true;
    }
    const bool in_band = std::abs(0.5F * (plane_uv_[lo].v + plane_uv_[hi].v) - v_mid) <= v_band;
    ends_total += 2;
    if (left) {
      ++ends_wall;
      if (in_band) edge_left_[n_left++] = sample;
    }
    bool right = false;
    for (const std::uint32_t q :
         {ring * columns + (hi_col + 1) % columns, ring * columns + (hi_col + columns - 1) % columns}) {
      if (!right && wall_beyond(hi, q, 0, true, sample)) right = true;
    }
    if (right) {
      ++ends_wall;
      if (in_band) edge_right_[n_right++] = sample;
    }
  }
  for (std::size_t t = 0; t < touched; ++t) {
    const std::uint32_t col = touched_columns_[t];
    const std::uint32_t lo = col_min_[col];
    const std::uint32_t hi = col_max_[col];
    col_min_[col] = kNone;  // leave the column tables clean for the next component
    col_max_[col] = kNone;
    const bool in_band = std::abs(0.5F * (plane_uv_[lo].u + plane_uv_[hi].u) - u_mid) <= u_band;
    EdgeSample sample{};
    bool bottom = false;
    for (const std::uint32_t q : {lo - columns, lo + columns}) {
      if (!bottom && wall_beyond(lo, q, 1, false, sample)) bottom = true;
    }
    ends_total += 2;
    if (bottom) {
      ++ends_wall;
      if (in_band) edge_bottom_[n_bottom++] = sample;
    }
    bool top = false;
    for (const std::uint32_t q : {hi - columns, hi + columns}) {
      if (!top && wall_beyond(hi, q, 1, true, sample)) top = true;
    }
    if (top) {
      ++ends_wall;
      if (in_band) edge_top_[n_top++] = sample;
    }
  }
  if (n_left == 0 || n_right == 0 || n_bottom == 0 || n_top == 0 ||
      static_cast<double>(ends_wall) < params_.min_wall_boundary_fraction * static_cast<double>(ends_total)) {
    ++report_.rejected_not_closed;
    return;
  }

  // Each sample bounds the edge between its open and its wall coordinate; where the bounds of all samples
  // overlap, the edge is the middle of the overlap, otherwise (noise, a curved edge) the median midpoint.
  auto locate = [&](std::vector<EdgeSample>& samples, std::size_t count, bool upwards) {
    float lo = std::numeric_limits<float>::lowest();
    float hi = std::numeric_limits<float>::max();
    for (std::size_t i = 0; i < count; ++i) {
      const float a = upwards ? samples[i].open : samples[i].wall;
      const float b = upwards ? samples[i].wall : samples[i].open;
      lo = std::max(lo, a);
      hi = std::min(hi, b);
      midpoints_[i] = 0.5F * (a + b);
    }
    if (lo <= hi) return 0.5 * (static_cast<double>(lo) + static_cast<double>(hi));
    const auto middle = midpoints_.begin() + static_cast<std::ptrdiff_t>(count / 2);
    std::nth_element(midpoints_.begin(), middle, midpoints_.begin() + static_cast<std::ptrdiff_t>(count));
    return static_cast<double>(*middle);
  };
  const double left = locate(edge_left_, n_left, false);
  const double right = locate(edge_right_, n_right, true);
  const double bottom = locate(edge_bottom_, n_bottom, false);
  const double top = locate(edge_top_, n_top, true);
  const double width = right - left;
  const double height = top - bottom;
  if (!(width >= params_.min_width_m && width <= params_.max_width_m && height >= params_.min_height_m &&
        height <= params_.max_height_m)) {
    ++report_.rejected_size;
    return;
  }
  const double u_centre = 0.5 * (left + right);
  const double v_centre = 0.5 * (bottom + top);

  // Empty box: returns within the passage depth that project into the opening block it.
  const double half_w = 0.5 * width - params_.box_margin_m;
  const double half_h = 0.5 * height - params_.box_margin_m;
  const double radius =
      std::clamp(params_.assumed_corner_radius_m - params_.box_margin_m, 0.0, std::min(half_w, half_h));
  std::size_t blocking = 0;
  for (std::uint32_t i = 0; i < box_point_count_; ++i) {
    const PlaneUv& uv = box_points_uv_[i];
    if (inside_rounded_rect(static_cast<double>(uv.u) - u_centre, static_cast<double>(uv.v) - v_centre, half_w, half_h,
                            radius))
      ++blocking;
  }
  if (static_cast<double>(blocking) > params_.max_blocking_fraction * static_cast<double>(pixel_count)) {
    ++report_.rejected_blocked;
    return;
  }
  if (candidate_count_ >= candidates_.size()) {
    ++report_.dropped_over_capacity;
    return;
  }
  const WallPlane& wall = report_.wall;
  OpeningCandidate& out = candidates_[candidate_count_++];
  out.centre_enu = plane_origin_ + u_centre * wall.width_axis_enu + v_centre * wall.height_axis_enu;
  out.normal_enu = wall.normal_enu;
  out.width_axis_enu = wall.width_axis_enu;
  out.width_m = width;
  out.height_m = height;
  out.plane_rms_m = wall.rms_m;
  out.plane_inliers = wall.inliers;
  out.open_pixels = static_cast<std::uint32_t>(pixel_count);
  out.edge_samples = static_cast<std::uint32_t>(n_left + n_right + n_bottom + n_top);
}

}  // namespace ballast::mission
