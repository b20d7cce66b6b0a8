#include "sim/ground_truth.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <numbers>

#include <Eigen/Geometry>

#include "sim/rng.hpp"

namespace ballast::sim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr std::uint64_t kInspectableVersion = 4;  // bump when the algorithm changes
constexpr char kCacheMagic[8] = {'B', 'L', 'S', 'T', 'I', 'N', 'S', '1'};

bool in_tank(const Scenario& s, const Eigen::Vector3d& p) {
  if (s.compartment_at(p, 1e-4)) return true;
  for (const Opening& o : s.openings) {
    if (o.hole_box().contains(p, 1e-4)) return true;
  }
  return false;
}

}  // namespace

// ---- samples ------------------------------------------------------------------------------------

SurfaceSamples SurfaceSamples::build(const Scenario& scenario, const WorldGeometry& geometry,
                                     const CollisionWorld& world) {
  SurfaceSamples out;
  const double spacing = 1.0 / std::sqrt(scenario.ground_truth.sample_density_per_m2);
  const auto& vertices = geometry.vertices();
  const auto& pieces = geometry.pieces();
  std::vector<SurfaceSample> raw;
  std::vector<Eigen::Vector2d> poly;
  std::vector<Eigen::Vector3d> points;
  for (const Face& face : geometry.faces()) {
    const Piece& piece = pieces[face.piece];
    const Eigen::Vector3d v0 = vertices[face.v[0]];
    const Eigen::Vector3d e1 = (vertices[face.v[1]] - v0).normalized();
    const Eigen::Vector3d e2 = face.normal.cross(e1);
    poly.clear();
    double area = 0;
    for (std::uint8_t k = 0; k < face.count; ++k) {
      const Eigen::Vector3d d = vertices[face.v[k]] - v0;
      poly.emplace_back(d.dot(e1), d.dot(e2));
    }
    for (std::uint8_t k = 1; k + 1 < face.count; ++k) {
      const Eigen::Vector2d a = poly[k] - poly[0];
      const Eigen::Vector2d b = poly[k + 1] - poly[0];
      area += 0.5 * std::abs(a.x() * b.y() - a.y() * b.x());
    }
    if (area < 1e-12) continue;
    Eigen::Vector2d lo = poly[0];
    Eigen::Vector2d hi = poly[0];
    for (const auto& p : poly) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    // A lattice of cell centres, the cell size adapted so that a rectangle face is tiled exactly.
    const long nu = std::max(1L, std::lround((hi.x() - lo.x()) / spacing));
    const long nv = std::max(1L, std::lround((hi.y() - lo.y()) / spacing));
    const double du = (hi.x() - lo.x()) / static_cast<double>(nu);
    const double dv = (hi.y() - lo.y()) / static_cast<double>(nv);
    points.clear();
    for (long i = 0; i < nu; ++i) {
      for (long j = 0; j < nv; ++j) {
        const Eigen::Vector2d p(lo.x() + (static_cast<double>(i) + 0.5) * du,
                                lo.y() + (static_cast<double>(j) + 0.5) * dv);
        bool inside = true;
        for (std::size_t k = 0; k < poly.size() && inside; ++k) {
          const Eigen::Vector2d a = poly[k];
          const Eigen::Vector2d b = poly[(k + 1) % poly.size()];
          inside = (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x()) >= -1e-12;
        }
        if (inside) points.push_back(v0 + p.x() * e1 + p.y() * e2);
      }
    }
    if (points.empty()) {
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (std::uint8_t k = 0; k < face.count; ++k) centroid += vertices[face.v[k]];
      points.push_back(centroid / face.count);
    }
    const auto weight = static_cast<float>(area / static_cast<double>(points.size()));
    const bool in_vc = std::find(scenario.mission.inspect_labels.begin(), scenario.mission.inspect_labels.end(),
                                 piece.label) != scenario.mission.inspect_labels.end() &&
                       (!piece.floor || scenario.mission.inspect_floor);
    for (const Eigen::Vector3d& p : points) {
      Eigen::Vector3d n = face.normal;
      bool visible = false;
      for (int side = 0; side < (face.two_sided ? 2 : 1) && !visible; ++side) {
        const Eigen::Vector3d ns = side == 0 ? n : Eigen::Vector3d(-n);
        const Eigen::Vector3d q = p + static_cast<double>(kSurfaceOffsetM) * ns;
        if (in_tank(scenario, q) && !world.inside_solid(q)) {
          visible = true;
          n = ns;
        }
      }
      if (!visible) continue;
      SurfaceSample s;
      s.position_m = p.cast<float>();
      s.normal = n.cast<float>();
      s.area_m2 = weight;
      s.label = piece.label;
      s.floor = piece.floor;
      s.two_sided = face.two_sided;
      s.in_vc = in_vc;
      raw.push_back(s);
    }
  }
  // Grid index: samples stored in cell order (a stable sort keeps the generation order in a cell).
  const Aabb bounds = geometry.bounds().expanded(out.cell_m_);
  out.origin_ = bounds.min;
  for (int k = 0; k < 3; ++k) {
    out.dims_[k] = std::max(1, static_cast<int>(std::ceil(bounds.size()[k] / out.cell_m_)));
  }
  const std::size_t cells = out.cell_index(out.dims_.x() - 1, out.dims_.y() - 1, out.dims_.z() - 1) + 1;
  std::vector<std::uint32_t> cell_of_sample(raw.size());
  std::vector<std::uint32_t> counts(cells + 1, 0);
  for (std::size_t i = 0; i < raw.size(); ++i) {
    const Eigen::Vector3i c = out.cell_of(raw[i].position_m.cast<double>());
    cell_of_sample[i] = static_cast<std::uint32_t>(out.cell_index(c.x(), c.y(), c.z()));
    ++counts[cell_of_sample[i] + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) counts[c + 1] += counts[c];
  out.cell_start_ = counts;
  out.samples_.resize(raw.size());
  std::vector<std::uint32_t> fill(counts.begin(), counts.end() - 1);
  for (std::size_t i = 0; i < raw.size(); ++i) out.samples_[fill[cell_of_sample[i]]++] = raw[i];
  return out;
}

Eigen::Vector3i SurfaceSamples::cell_of(const Eigen::Vector3d& p) const {
  Eigen::Vector3i c;
  for (int k = 0; k < 3; ++k) {
    c[k] = std::clamp(static_cast<int>(std::floor((p[k] - origin_[k]) / cell_m_)), 0, dims_[k] - 1);
  }
  return c;
}

double SurfaceSamples::area_m2(Label label) const {
  double a = 0;
  for (const auto& s : samples_) a += s.label == label ? static_cast<double>(s.area_m2) : 0.0;
  return a;
}

std::uint64_t SurfaceSamples::hash() const {
  Fnv1a64 h;
  for (const auto& s : samples_) {
    h.add(s.position_m.data(), 3 * sizeof(float));
    h.add(s.normal.data(), 3 * sizeof(float));
    h.add_value(s.area_m2);
    h.add_value(static_cast<std::uint8_t>(s.label));
    h.add_value(static_cast<std::uint8_t>(s.floor | (s.two_sided << 1U) | (s.in_vc << 2U)));
  }
  return h.value();
}

// ---- camera -------------------------------------------------------------------------------------

CameraModel::CameraModel(const CameraSpec& spec) {
  pitch_up_rad = spec.pitch_up_deg * kDegToRad;
  half_vfov_rad = 0.5 * spec.vfov_deg * kDegToRad;
  tan_half_h = std::tan(0.5 * spec.hfov_deg * kDegToRad);
  tan_half_v = std::tan(half_vfov_rad);
  body_to_camera.position = spec.mount_xyz_m;
  // Rotating about body y by -pitch lifts the optical axis (x) by +pitch (FLU: +y is left).
  body_to_camera.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(-pitch_up_rad, Eigen::Vector3d::UnitY()));
}

// ---- inspectable set ----------------------------------------------------------------------------

std::filesystem::path default_cache_dir() {
  if (const char* dir = std::getenv("BALLAST_CACHE_DIR"); dir != nullptr && *dir != '\0') return dir;
  return std::filesystem::temp_directory_path() / "ballast-cache";
}

namespace {

std::uint64_t inspectable_key(const Scenario& s, const WorldGeometry& geometry, const SurfaceSamples& samples) {
  Fnv1a64 h;
  h.add_value(kInspectableVersion);
  h.add_value(geometry.hash());
  h.add_value(samples.hash());
  for (double v : {s.mission.delta_max_m, s.mission.max_flight_height_m, s.camera.pitch_up_deg, s.camera.vfov_deg,
                   s.ground_truth.pose_grid_m, s.ground_truth.pose_clearance_m, s.vehicle.box_size_m.x(),
                   s.vehicle.box_size_m.y(), s.vehicle.box_size_m.z(), s.ground_truth.pose_yaw_step_deg,
                   s.camera.hfov_deg, s.camera.mount_xyz_m.x(), s.camera.mount_xyz_m.y(), s.camera.mount_xyz_m.z()}) {
    h.add_value(v);
  }
  return h.value();
}

bool read_cache(const std::filesystem::path& file, std::uint64_t key, std::size_t count,
                std::vector<std::uint8_t>& out) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return false;
  char magic[8];
  std::uint64_t file_key = 0;
  std::uint64_t file_count = 0;
  in.read(magic, 8);
  in.read(reinterpret_cast<char*>(&file_key), sizeof(file_key));
  in.read(reinterpret_cast<char*>(&file_count), sizeof(file_count));
  if (!in || std::memcmp(magic, kCacheMagic, 8) != 0 || file_key != key || file_count != count) return false;
  out.assign(count, 0);
  in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(count));
  if (!in) return false;
  for (std::uint8_t v : out) {
    if (v > 1) return false;
  }
  return true;
}

}  // namespace

WitnessSearch::WitnessSearch(const Scenario& scenario, const RayScene& scene, const CollisionWorld& world)
    : scene_(&scene),
      camera_(scenario.camera),
      delta_max_m_(scenario.mission.delta_max_m),
      grid_m_(scenario.ground_truth.pose_grid_m) {
  const Aabb bounds = scenario.bounds();
  min_ = bounds.min;
  for (int k = 0; k < 3; ++k) dims_[k] = std::max(1, static_cast<int>(std::ceil(bounds.size()[k] / grid_m_)));
  // The loader keeps the step at 0 or in [5, 90]; a spec built in code is held there too (a non-finite step is the
  // default's 15°), so that the box classes fit a 64-bit mask (at most 36).
  double yaw_step_deg = scenario.ground_truth.pose_yaw_step_deg;
  if (!std::isfinite(yaw_step_deg)) yaw_step_deg = GroundTruthSpec{}.pose_yaw_step_deg;
  headings_ = yaw_step_deg > 0;
  if (headings_) yaw_step_deg = std::clamp(yaw_step_deg, 5.0, 90.0);
  // An even count (the step rounded to divide 180°), so that a heading's box is also the one half a turn on.
  const int yaw_count = headings_ ? 2 * std::max(1, static_cast<int>(std::lround(180.0 / yaw_step_deg))) : 0;
  box_classes_ = headings_ ? yaw_count / 2 : 1;
  std::vector<Eigen::Matrix3d> axes;
  for (int j = 0; j < yaw_count; ++j) {
    const double yaw = 2.0 * std::numbers::pi * j / yaw_count;
    const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    axes.push_back(r);
    yaw_rad_.push_back(yaw);
    mount_world_.push_back(r * camera_.body_to_camera.position);
    world_to_camera_.push_back((r * camera_.body_to_camera.orientation.toRotationMatrix()).transpose());
  }
  mount_reach_m_ = headings_ ? camera_.body_to_camera.position.norm() : 0.0;

  valid_.assign(
      static_cast<std::size_t>(dims_.x()) * static_cast<std::size_t>(dims_.y()) * static_cast<std::size_t>(dims_.z()),
      0);
  const double search = std::max(scenario.ground_truth.pose_clearance_m, 1e-3);
  const Eigen::Vector3d half = 0.5 * scenario.vehicle.box_size_m;
  OrientedBox any_heading;  // holds the box at every heading: clear here, clear at all of them
  any_heading.half_size = Eigen::Vector3d(half.head<2>().norm(), half.head<2>().norm(), half.z());
  OrientedBox box;
  box.half_size = half;
  const std::uint64_t all_classes = (std::uint64_t{1} << box_classes_) - 1;  // at most 36 classes (step ≥ 5°)
  for (int z = 0; z < dims_.z(); ++z) {
    for (int y = 0; y < dims_.y(); ++y) {
      for (int x = 0; x < dims_.x(); ++x) {
        const Eigen::Vector3i cell(x, y, z);
        const Eigen::Vector3d c = centre(cell);
        if (c.z() > scenario.mission.max_flight_height_m || !scenario.compartment_at(c)) continue;
        std::uint64_t mask = 0;
        if (!headings_) {
          box.centre = c;
          mask = world.nearest(box, search).distance_m < search ? 0 : 1;
        } else {
          any_heading.centre = c;
          if (world.nearest(any_heading, search).distance_m >= search) {
            mask = all_classes;
          } else {
            box.centre = c;
            for (int j = 0; j < box_classes_; ++j) {
              box.axes = axes[static_cast<std::size_t>(j)];
              if (world.nearest(box, search).distance_m >= search) mask |= std::uint64_t{1} << j;
            }
          }
        }
        valid_[index(cell)] = mask;
        candidate_poses_ += mask != 0 ? 1U : 0U;
      }
    }
  }
  // Offsets to try, nearest first: a sample is usually seen from the closest valid pose. The camera sits on its
  // mount, so a pose a little beyond δ_max may still hold it within δ_max.
  const double reach_m = delta_max_m_ + mount_reach_m_;
  const int reach = static_cast<int>(std::ceil(reach_m / grid_m_)) + 1;
  for (int dz = -reach; dz <= reach; ++dz)
    for (int dy = -reach; dy <= reach; ++dy)
      for (int dx = -reach; dx <= reach; ++dx) {
        if (std::sqrt(dx * dx + dy * dy + dz * dz) * grid_m_ <= reach_m + grid_m_) offsets_.emplace_back(dx, dy, dz);
      }
  std::stable_sort(offsets_.begin(), offsets_.end(), [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    return a.squaredNorm() < b.squaredNorm();
  });
}

bool WitnessSearch::sees(const Eigen::Vector3d& q, const Eigen::Vector3d& n, bool two_sided,
                         const Eigen::Vector3d& camera_m, const Eigen::Matrix3d* world_to_camera) const {
  const Eigen::Vector3d d = q - camera_m;  // camera -> sample
  const double dist = d.norm();
  if (dist > delta_max_m_ || dist < 1e-6) return false;
  if (!two_sided && n.dot(d) >= 0) return false;  // the face looks away from this pose
  if (world_to_camera != nullptr) {
    if (!camera_.in_frustum(*world_to_camera * d)) return false;
  } else {
    const double elevation = std::atan2(d.z(), d.head<2>().norm());
    if (elevation < camera_.pitch_up_rad - camera_.half_vfov_rad ||
        elevation > camera_.pitch_up_rad + camera_.half_vfov_rad) {
      return false;
    }
  }
  return !scene_->occluded(camera_m.cast<float>(), (d / dist).cast<float>(), static_cast<float>(dist) - 0.001f);
}

Result<InspectableSet> inspectable_set(const Scenario& scenario, const WorldGeometry& geometry,
                                       const SurfaceSamples& samples, const RayScene& scene,
                                       const CollisionWorld& world, const std::filesystem::path& cache_dir) {
  InspectableSet result;
  const std::uint64_t key = inspectable_key(scenario, geometry, samples);
  if (!cache_dir.empty()) {
    char name[64];
    std::snprintf(name, sizeof(name), "inspectable-%016llx.bin", static_cast<unsigned long long>(key));
    result.cache_file = cache_dir / name;
    if (read_cache(result.cache_file, key, samples.size(), result.inspectable)) {
      result.from_cache = true;
      return result;
    }
  }

  const WitnessSearch search(scenario, scene, world);
  result.candidate_poses = search.candidate_poses();
  result.inspectable.assign(samples.size(), 0);
  const auto& all = samples.samples();
  for (std::size_t i = 0; i < all.size(); ++i) {
    result.inspectable[i] = search.for_each_witness(all[i], [](const Witness&) { return false; }) ? 1 : 0;
  }

  if (!cache_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(cache_dir, ec);
    const std::filesystem::path tmp = result.cache_file.string() + ".tmp";
    std::ofstream out(tmp, std::ios::binary);
    const std::uint64_t count = result.inspectable.size();
    out.write(kCacheMagic, 8);
    out.write(reinterpret_cast<const char*>(&key), sizeof(key));
    out.write(reinterpret_cast<const char*>(&count), sizeof(count));
    out.write(reinterpret_cast<const char*>(result.inspectable.data()), static_cast<std::streamsize>(count));
    out.close();
    if (out) std::filesystem::rename(tmp, result.cache_file, ec);
    if (!out || ec) {
      std::filesystem::remove(tmp, ec);
      return Error{result.cache_file.string() + ": cannot write the inspectable-set cache"};
    }
  }
  return result;
}

// ---- coverage -----------------------------------------------------------------------------------

CoverageReport coverage_report(const SurfaceSamples& samples, const std::vector<std::uint8_t>& inspectable,
                               const std::vector<float>& min_distance_m) {
  CoverageReport r;
  const auto& all = samples.samples();
  for (std::size_t i = 0; i < all.size(); ++i) {
    const SurfaceSample& s = all[i];
    LabelCoverage& l = r.by_label[static_cast<std::size_t>(s.label)];
    const auto a = static_cast<double>(s.area_m2);
    l.area_m2 += a;
    if (!s.in_vc) continue;
    const bool insp = i < inspectable.size() && inspectable[i] != 0;
    const bool seen = i < min_distance_m.size() && std::isfinite(min_distance_m[i]);
    l.vc_area_m2 += a;
    if (insp) l.inspectable_m2 += a;
    if (seen) l.seen_m2 += a;
    if (insp && seen) l.seen_inspectable_m2 += a;
  }
  for (const LabelCoverage& l : r.by_label) {
    r.vc_area_m2 += l.vc_area_m2;
    r.vc_inspectable_m2 += l.inspectable_m2;
    r.vc_seen_inspectable_m2 += l.seen_inspectable_m2;
  }
  return r;
}

CoverageTracker::CoverageTracker(const SurfaceSamples& samples, const RayScene& scene, const CameraSpec& camera,
                                 double delta_max_m)
    : samples_(&samples),
      scene_(&scene),
      camera_(camera),
      delta_max_m_(delta_max_m),
      min_distance_m_(samples.size(), std::numeric_limits<float>::infinity()) {}

std::size_t CoverageTracker::observe(const Pose& world_camera) {
  const Eigen::Vector3d c = world_camera.position;
  const Eigen::Matrix3d r_t = world_camera.orientation.toRotationMatrix().transpose();
  const auto& all = samples_->samples();
  std::size_t updated = 0;
  samples_->for_each_near(c, delta_max_m_, [&](std::uint32_t i) {
    const SurfaceSample& s = all[i];
    const Eigen::Vector3d n = s.normal.cast<double>();
    const Eigen::Vector3d q = s.position_m.cast<double>() + static_cast<double>(kSurfaceOffsetM) * n;
    const Eigen::Vector3d d = q - c;
    const double dist = d.norm();
    if (dist > delta_max_m_ || dist < 1e-6 || static_cast<float>(dist) >= min_distance_m_[i]) return;
    if (!s.two_sided && n.dot(d) >= 0) return;
    if (!camera_.in_frustum(r_t * d)) return;
    if (scene_->occluded(c.cast<float>(), (d / dist).cast<float>(), static_cast<float>(dist) - 0.001f)) return;
    min_distance_m_[i] = static_cast<float>(dist);
    ++updated;
  });
  return updated;
}

}  // namespace ballast::sim
