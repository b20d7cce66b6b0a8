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
constexpr float kSurfaceOffsetM = 0.002f;         // samples are tested 2 mm off the surface, in the free space
constexpr std::uint64_t kInspectableVersion = 3;  // bump when the algorithm changes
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
                   s.vehicle.box_size_m.y(), s.vehicle.box_size_m.z()}) {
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

  // Candidate camera positions: centres of a grid, inside a compartment, under the cap, with the
  // (axis-aligned) robot box clear of the world by pose_clearance_m.
  const double g = scenario.ground_truth.pose_grid_m;
  const Aabb bounds = scenario.bounds();
  Eigen::Vector3i dims;
  for (int k = 0; k < 3; ++k) dims[k] = std::max(1, static_cast<int>(std::ceil(bounds.size()[k] / g)));
  auto index = [&](int x, int y, int z) {
    return (static_cast<std::size_t>(z) * static_cast<std::size_t>(dims.y()) + static_cast<std::size_t>(y)) *
               static_cast<std::size_t>(dims.x()) +
           static_cast<std::size_t>(x);
  };
  auto centre = [&](int x, int y, int z) {
    return Eigen::Vector3d(bounds.min.x() + (x + 0.5) * g, bounds.min.y() + (y + 0.5) * g,
                           bounds.min.z() + (z + 0.5) * g);
  };
  std::vector<std::uint8_t> valid(index(dims.x() - 1, dims.y() - 1, dims.z() - 1) + 1, 0);
  OrientedBox box;
  box.half_size = 0.5 * scenario.vehicle.box_size_m;
  const double clearance = scenario.ground_truth.pose_clearance_m;
  for (int z = 0; z < dims.z(); ++z) {
    for (int y = 0; y < dims.y(); ++y) {
      for (int x = 0; x < dims.x(); ++x) {
        const Eigen::Vector3d c = centre(x, y, z);
        if (c.z() > scenario.mission.max_flight_height_m || !scenario.compartment_at(c)) continue;
        box.centre = c;
        const double search = std::max(clearance, 1e-3);
        if (world.nearest(box, search).distance_m < search) continue;
        valid[index(x, y, z)] = 1;
        ++result.candidate_poses;
      }
    }
  }
  // Offsets to try, nearest first: a sample is usually seen from the closest valid pose.
  const double delta_max = scenario.mission.delta_max_m;
  const int reach = static_cast<int>(std::ceil(delta_max / g)) + 1;
  std::vector<Eigen::Vector3i> offsets;
  for (int dz = -reach; dz <= reach; ++dz)
    for (int dy = -reach; dy <= reach; ++dy)
      for (int dx = -reach; dx <= reach; ++dx) {
        if (std::sqrt(dx * dx + dy * dy + dz * dz) * g <= delta_max + g) offsets.emplace_back(dx, dy, dz);
      }
  std::stable_sort(offsets.begin(), offsets.end(), [](const Eigen::Vector3i& a, const Eigen::Vector3i& b) {
    return a.squaredNorm() < b.squaredNorm();
  });

  const CameraModel camera(scenario.camera);
  const double el_min = camera.pitch_up_rad - camera.half_vfov_rad;
  const double el_max = camera.pitch_up_rad + camera.half_vfov_rad;
  result.inspectable.assign(samples.size(), 0);
  const auto& all = samples.samples();
  for (std::size_t i = 0; i < all.size(); ++i) {
    const SurfaceSample& s = all[i];
    const Eigen::Vector3d n = s.normal.cast<double>();
    const Eigen::Vector3d q = s.position_m.cast<double>() + static_cast<double>(kSurfaceOffsetM) * n;
    Eigen::Vector3i cell;
    for (int k = 0; k < 3; ++k) cell[k] = static_cast<int>(std::floor((q[k] - bounds.min[k]) / g));
    for (const Eigen::Vector3i& off : offsets) {
      const Eigen::Vector3i c = cell + off;
      if ((c.array() < 0).any() || (c.array() >= dims.array()).any()) continue;
      if (valid[index(c.x(), c.y(), c.z())] == 0) continue;
      const Eigen::Vector3d p = centre(c.x(), c.y(), c.z());
      const Eigen::Vector3d d = q - p;  // camera -> sample
      const double dist = d.norm();
      if (dist > delta_max || dist < 1e-6) continue;
      if (!s.two_sided && n.dot(d) >= 0) continue;  // the face looks away from this pose
      const double elevation = std::atan2(d.z(), d.head<2>().norm());
      if (elevation < el_min || elevation > el_max) continue;
      if (scene.occluded(p.cast<float>(), (d / dist).cast<float>(), static_cast<float>(dist) - 0.001f)) continue;
      result.inspectable[i] = 1;
      break;
    }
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
