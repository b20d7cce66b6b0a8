#include "sim/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "sim/rng.hpp"

namespace ballast::sim {
namespace {

constexpr double kMinExtentM = 1e-6;

bool degenerate(const Aabb& b) { return ((b.max - b.min).array() < kMinExtentM).any(); }

/// Subtracts every cut from every box; boxes outside all cuts pass through unchanged.
std::vector<Aabb> subtract_all(std::vector<Aabb> boxes, const std::vector<Aabb>& cuts) {
  for (const Aabb& cut : cuts) {
    std::vector<Aabb> next;
    next.reserve(boxes.size());
    for (const Aabb& b : boxes) {
      if (!b.overlaps(cut)) {
        next.push_back(b);
        continue;
      }
      for (const Aabb& part : subtract_box(b, cut)) next.push_back(part);
    }
    boxes = std::move(next);
  }
  return boxes;
}

/// Evenly spaced positions strictly inside [lo, hi] at `spacing`, centred in the interval.
std::vector<double> spaced_positions(double lo, double hi, double spacing) {
  std::vector<double> out;
  const double length = hi - lo;
  const int count = static_cast<int>(std::floor(length / spacing + 1e-9)) - 1;
  if (count <= 0) {
    if (length > spacing * 0.75) out.push_back(0.5 * (lo + hi));
    return out;
  }
  const double first = lo + 0.5 * (length - (count - 1) * spacing);
  for (int k = 0; k < count; ++k) out.push_back(first + k * spacing);
  return out;
}

Eigen::Vector3d axis_vec(int axis, double u_value, int u_axis, double v_value, int v_axis, double w_value) {
  Eigen::Vector3d p;
  p[axis] = w_value;
  p[u_axis] = u_value;
  p[v_axis] = v_value;
  return p;
}

// A 2-D rectangle in the (u, z) plane of a wall.
struct Rect {
  double u0, u1, z0, z1;
};

std::vector<Rect> subtract_rect(const Rect& r, const Rect& c) {
  std::vector<Rect> out;
  if (c.u1 <= r.u0 || c.u0 >= r.u1 || c.z1 <= r.z0 || c.z0 >= r.z1) return {r};
  if (c.u0 > r.u0) out.push_back({r.u0, c.u0, r.z0, r.z1});
  if (c.u1 < r.u1) out.push_back({c.u1, r.u1, r.z0, r.z1});
  const double u0 = std::max(r.u0, c.u0);
  const double u1 = std::min(r.u1, c.u1);
  if (c.z0 > r.z0) out.push_back({u0, u1, r.z0, c.z0});
  if (c.z1 < r.z1) out.push_back({u0, u1, c.z1, r.z1});
  return out;
}

// One profile (longitudinal) as boxes: `plate` is the plate surface coordinate along `normal_axis`,
// `sign` points into the compartment, `lateral` the centre of the web along `lateral_axis`; the
// profile runs along `long_axis` over [long_min, long_max].
std::vector<Aabb> profile_boxes(const LongitudinalSpec& spec, int normal_axis, double plate, double sign,
                                int lateral_axis, double lateral, int long_axis, double long_min, double long_max) {
  auto make = [&](double n0, double n1, double l0, double l1) {
    Aabb b;
    b.min[long_axis] = long_min;
    b.max[long_axis] = long_max;
    const double a = plate + sign * n0;
    const double c = plate + sign * n1;
    b.min[normal_axis] = std::min(a, c);
    b.max[normal_axis] = std::max(a, c);
    b.min[lateral_axis] = lateral + l0;
    b.max[lateral_axis] = lateral + l1;
    return b;
  };
  const double tw = spec.web_thickness_m;
  std::vector<Aabb> boxes;
  boxes.push_back(make(0.0, spec.web_height_m, -0.5 * tw, 0.5 * tw));
  if (spec.profile == ProfileKind::kL) {
    boxes.push_back(make(spec.web_height_m, spec.web_height_m + spec.flange_thickness_m, -0.5 * tw,
                         -0.5 * tw + spec.flange_width_m));
  } else {
    // Bulb flat: a thickened tip on one side of the web, flush with its edge.
    boxes.push_back(make(spec.web_height_m - 2.0 * spec.flange_thickness_m, spec.web_height_m, 0.5 * tw,
                         0.5 * tw + spec.flange_width_m - tw));
  }
  return boxes;
}

Aabb union_bounds(const std::vector<Aabb>& boxes) {
  Aabb b{Eigen::Vector3d::Constant(1e300), Eigen::Vector3d::Constant(-1e300)};
  for (const Aabb& x : boxes) {
    b.min = b.min.cwiseMin(x.min);
    b.max = b.max.cwiseMax(x.max);
  }
  return b;
}

class Generator {
 public:
  Generator(const Scenario& s, WorldGeometry& g) : s_(s), g_(g), rng_(derive_seed(s.seed, 1)) {}

  void run() {
    for (std::size_t i = 0; i < s_.compartments.size(); ++i) plates(i);
    shared_walls();
    std::vector<Aabb> plate_boxes = std::move(plate_boxes_);
    std::vector<Aabb> holes;
    for (const Opening& o : s_.openings) {
      Aabb tunnel = o.hole_box();
      const double t = std::max(s_.compartments[o.a].plate_thickness_m, s_.compartments[o.b].plate_thickness_m);
      tunnel.min[o.axis] -= t;
      tunnel.max[o.axis] += t;
      holes.push_back(tunnel);
    }
    for (std::size_t k = 0; k < plate_boxes.size(); ++k) {
      for (const Aabb& b : subtract_all({plate_boxes[k]}, holes)) g_.add_box(b, Label::kPlate, plate_floor_[k]);
    }
    for (const Opening& o : s_.openings) fillets(o);
    for (std::size_t i = 0; i < s_.compartments.size(); ++i) structure(i);
  }

 private:
  void add_plate(const Aabb& b, bool floor) {
    plate_boxes_.push_back(b);
    plate_floor_.push_back(floor);
  }

  void plates(std::size_t index) {
    const Compartment& c = s_.compartments[index];
    const Aabb& in = c.interior;
    const double t = c.plate_thickness_m;
    add_plate({{in.min.x() - t, in.min.y() - t, in.min.z() - t}, {in.max.x() + t, in.max.y() + t, in.min.z()}}, true);
    add_plate({{in.min.x() - t, in.min.y() - t, in.max.z()}, {in.max.x() + t, in.max.y() + t, in.max.z() + t}}, false);
    for (int axis = 0; axis < 2; ++axis) {
      const int u = 1 - axis;
      for (int side = 0; side < 2; ++side) {
        const double face = side == 0 ? in.min[axis] : in.max[axis];
        // The face, extended by a plate thickness so it overlaps the floor, ceiling and side walls.
        std::vector<Rect> rects = {{in.min[u] - t, in.max[u] + t, in.min.z() - t, in.max.z() + t}};
        for (std::size_t j = 0; j < s_.compartments.size(); ++j) {
          if (j == index) continue;
          const Compartment& n = s_.compartments[j];
          const double gap = side == 0 ? face - n.interior.max[axis] : n.interior.min[axis] - face;
          const double max_gap = std::max(t, n.plate_thickness_m) + 1e-6;
          if (gap < 0.001 || gap > max_gap) continue;
          const Rect shared{std::max(in.min[u], n.interior.min[u]), std::min(in.max[u], n.interior.max[u]),
                            std::max(in.min.z(), n.interior.min.z()), std::min(in.max.z(), n.interior.max.z())};
          if (shared.u1 - shared.u0 <= 1e-6 || shared.z1 - shared.z0 <= 1e-6) continue;
          std::vector<Rect> next;
          for (const Rect& r : rects) {
            for (const Rect& part : subtract_rect(r, shared)) next.push_back(part);
          }
          rects = std::move(next);
        }
        for (const Rect& r : rects) {
          Aabb b;
          b.min[axis] = side == 0 ? face - t : face;
          b.max[axis] = side == 0 ? face : face + t;
          b.min[u] = r.u0;
          b.max[u] = r.u1;
          b.min.z() = r.z0;
          b.max.z() = r.z1;
          add_plate(b, false);
        }
      }
    }
  }

  // One slab fills the gap between each pair of neighbours, over their shared face, extended by the
  // thinner plate so it overlaps whatever it meets at its edges (no cracks at T-joints).
  void shared_walls() {
    for (std::size_t i = 0; i < s_.compartments.size(); ++i) {
      for (std::size_t j = 0; j < s_.compartments.size(); ++j) {
        if (i == j) continue;
        const Compartment& a = s_.compartments[i];
        const Compartment& b = s_.compartments[j];
        for (int axis = 0; axis < 2; ++axis) {
          const int u = 1 - axis;
          const double gap = b.interior.min[axis] - a.interior.max[axis];
          const double max_gap = std::max(a.plate_thickness_m, b.plate_thickness_m) + 1e-6;
          if (gap < 0.001 || gap > max_gap) continue;
          const double eps = std::min(a.plate_thickness_m, b.plate_thickness_m);
          Aabb w;
          w.min[axis] = a.interior.max[axis];
          w.max[axis] = b.interior.min[axis];
          w.min[u] = std::max(a.interior.min[u], b.interior.min[u]);
          w.max[u] = std::min(a.interior.max[u], b.interior.max[u]);
          w.min.z() = std::max(a.interior.min.z(), b.interior.min.z());
          w.max.z() = std::min(a.interior.max.z(), b.interior.max.z());
          if (w.max[u] - w.min[u] <= 1e-6 || w.max.z() - w.min.z() <= 1e-6) continue;
          w.min[u] -= eps;
          w.max[u] += eps;
          w.min.z() -= eps;
          w.max.z() += eps;
          add_plate(w, false);
        }
      }
    }
  }

  // Rounded corners: each corner of the rectangular hole gets a fan of triangles between the corner
  // and a quarter circle, extruded through the wall.
  void fillets(const Opening& o) {
    if (o.corner_radius_m <= 1e-6) return;
    constexpr int kSegments = 6;
    const int u = 1 - o.axis;
    const double r = o.corner_radius_m;
    const Eigen::Vector3d extrusion = (o.wall_max_m - o.wall_min_m) * o.normal_a_to_b();
    for (int su = -1; su <= 1; su += 2) {
      for (int sz = -1; sz <= 1; sz += 2) {
        const double pu = o.centre_m[u] + su * 0.5 * o.width_m;
        const double pz = o.centre_m.z() + sz * 0.5 * o.height_m;
        const double cu = pu - su * r;
        const double cz = pz - sz * r;
        auto point = [&](double pu_value, double pz_value) {
          return axis_vec(o.axis, pu_value, u, pz_value, 2, o.wall_min_m);
        };
        const Eigen::Vector3d corner = point(pu, pz);
        for (int k = 0; k < kSegments; ++k) {
          const double t0 = 0.5 * std::numbers::pi * k / kSegments;
          const double t1 = 0.5 * std::numbers::pi * (k + 1) / kSegments;
          const Eigen::Vector3d a = point(cu + su * r * std::cos(t0), cz + sz * r * std::sin(t0));
          const Eigen::Vector3d b = point(cu + su * r * std::cos(t1), cz + sz * r * std::sin(t1));
          g_.add_prism(corner, a, b, extrusion, Label::kPlate);
        }
      }
    }
  }

  // Keep-outs in front of every opening of a compartment, so the robot's access path stays clear.
  std::vector<Aabb> access_keepouts(std::size_t index) const {
    std::vector<Aabb> out;
    for (const Opening& o : s_.openings) {
      if (o.a != index && o.b != index) continue;
      Aabb k = o.hole_box().expanded(s_.structure.access_margin_m);
      k.min[o.axis] = o.wall_min_m - s_.structure.access_depth_m;
      k.max[o.axis] = o.wall_max_m + s_.structure.access_depth_m;
      out.push_back(k);
    }
    return out;
  }

  void add_structure_boxes(const std::vector<Aabb>& boxes, Label label, const std::vector<Aabb>& keepouts) {
    for (const Aabb& b : subtract_all(boxes, keepouts)) g_.add_box(b, label);
  }

  struct Longitudinal {
    std::vector<Aabb> boxes;
    int normal_axis = 2;
    double sign = 1;
    double lateral = 0;
    int lateral_axis = 1;
  };

  void structure(std::size_t index) {
    const StructureSpec& st = s_.structure;
    const Compartment& c = s_.compartments[index];
    const Aabb& in = c.interior;
    const std::vector<Aabb> keepouts = access_keepouts(index);

    std::vector<Longitudinal> longs;
    if (st.longitudinals) {
      const LongitudinalSpec& L = *st.longitudinals;
      if (L.on_floor || L.on_ceiling) {
        for (double y : spaced_positions(in.min.y(), in.max.y(), L.spacing_m)) {
          if (L.on_floor)
            longs.push_back({profile_boxes(L, 2, in.min.z(), 1.0, 1, y, 0, in.min.x(), in.max.x()), 2, 1.0, y, 1});
          if (L.on_ceiling)
            longs.push_back({profile_boxes(L, 2, in.max.z(), -1.0, 1, y, 0, in.min.x(), in.max.x()), 2, -1.0, y, 1});
        }
      }
      if (L.on_side_walls) {
        for (double z : spaced_positions(in.min.z(), in.max.z(), L.spacing_m)) {
          longs.push_back({profile_boxes(L, 1, in.min.y(), 1.0, 2, z, 0, in.min.x(), in.max.x()), 1, 1.0, z, 2});
          longs.push_back({profile_boxes(L, 1, in.max.y(), -1.0, 2, z, 0, in.min.x(), in.max.x()), 1, -1.0, z, 2});
        }
      }
      for (const Longitudinal& l : longs) add_structure_boxes(l.boxes, Label::kLongitudinal, keepouts);
    }

    std::vector<double> frames_x;
    if (st.web_frames) {
      const WebFrameSpec& W = *st.web_frames;
      frames_x = spaced_positions(in.min.x(), in.max.x(), W.spacing_m);
      for (double x : frames_x) web_frame(in, W, x, longs, keepouts);
    }

    if (st.brackets && st.web_frames && st.longitudinals) {
      const BracketSpec& B = *st.brackets;
      const LongitudinalSpec& L = *st.longitudinals;
      const double height = L.web_height_m + L.flange_thickness_m;
      for (double x : frames_x) {
        const double face = x + 0.5 * st.web_frames->thickness_m;
        for (const Longitudinal& l : longs) {
          // The bracket lies in the plane of the longitudinal's web, beside it, on the +x face of the
          // frame: one leg along the profile top, one up the frame.
          const double plate =
              l.normal_axis == 2 ? (l.sign > 0 ? in.min.z() : in.max.z()) : (l.sign > 0 ? in.min.y() : in.max.y());
          const double top = plate + l.sign * height;
          const double lateral0 = l.lateral + 0.5 * L.web_thickness_m;
          auto p = [&](double along_x, double along_normal) {
            Eigen::Vector3d v;
            v.x() = along_x;
            v[l.normal_axis] = along_normal;
            v[l.lateral_axis] = lateral0;
            return v;
          };
          Eigen::Vector3d extrusion = Eigen::Vector3d::Zero();
          extrusion[l.lateral_axis] = B.thickness_m;
          const Eigen::Vector3d a = p(face, top);
          const Eigen::Vector3d b = p(face + B.leg_m, top);
          const Eigen::Vector3d cc = p(face, top + l.sign * B.leg_m);
          Aabb bounds{a.cwiseMin(b).cwiseMin(cc), (a.cwiseMax(b).cwiseMax(cc)) + extrusion};
          bool blocked = false;
          for (const Aabb& k : keepouts) blocked = blocked || bounds.overlaps(k);
          if (!blocked) g_.add_prism(a, b, cc, extrusion, Label::kBracket);
        }
      }
    }

    if (st.stiffeners) {
      const StiffenerSpec& F = *st.stiffeners;
      for (int side = 0; side < 2; ++side) {
        const double wall = side == 0 ? in.min.x() : in.max.x();
        const double sign = side == 0 ? 1.0 : -1.0;
        std::vector<Aabb> boxes;
        for (double y : spaced_positions(in.min.y(), in.max.y(), F.spacing_m)) {
          Aabb b;
          b.min.x() = std::min(wall, wall + sign * F.depth_m);
          b.max.x() = std::max(wall, wall + sign * F.depth_m);
          b.min.y() = y - 0.5 * F.thickness_m;
          b.max.y() = y + 0.5 * F.thickness_m;
          b.min.z() = in.min.z();
          b.max.z() = in.max.z();
          boxes.push_back(b);
        }
        add_structure_boxes(boxes, Label::kStiffener, keepouts);
      }
    }

    if (st.anodes) anodes(in, *st.anodes, longs, frames_x, keepouts);
  }

  void web_frame(const Aabb& in, const WebFrameSpec& W, double x, const std::vector<Longitudinal>& longs,
                 const std::vector<Aabb>& keepouts) {
    const double d = W.depth_m;
    const double x0 = x - 0.5 * W.thickness_m;
    const double x1 = x + 0.5 * W.thickness_m;
    // Segments: floor, ceiling (span y), two sides (span z). Each: normal axis, plate, sign, span axis.
    struct Segment {
      int normal_axis;
      double plate;
      double sign;
      int span_axis;
    };
    const std::array<Segment, 4> segments = {Segment{2, in.min.z(), 1.0, 1}, Segment{2, in.max.z(), -1.0, 1},
                                             Segment{1, in.min.y(), 1.0, 2}, Segment{1, in.max.y(), -1.0, 2}};
    std::vector<Aabb> cuts = keepouts;
    double notch_depth = 0;
    for (const Longitudinal& l : longs) {
      Aabb slot = union_bounds(l.boxes).expanded(W.cutout_clearance_m);
      slot.min.x() = x0 - 1.0;
      slot.max.x() = x1 + 1.0;
      cuts.push_back(slot);
      notch_depth = std::max(notch_depth, union_bounds(l.boxes).size()[l.normal_axis] + W.cutout_clearance_m);
    }
    for (const Segment& seg : segments) {
      Aabb b;
      b.min.x() = x0;
      b.max.x() = x1;
      b.min[seg.normal_axis] = std::min(seg.plate, seg.plate + seg.sign * d);
      b.max[seg.normal_axis] = std::max(seg.plate, seg.plate + seg.sign * d);
      b.min[seg.span_axis] = in.min[seg.span_axis];
      b.max[seg.span_axis] = in.max[seg.span_axis];
      std::vector<Aabb> seg_cuts = cuts;
      // Lightening holes between the notches and the free edge, away from the ring's corners.
      const double lo = notch_depth + 0.03;
      const double hi = d - 0.04;
      if (W.hole_length_m > 0 && W.hole_height_m > 0 && hi - lo >= W.hole_height_m) {
        const double centre_n = 0.5 * (lo + hi);
        for (double s : spaced_positions(in.min[seg.span_axis] + d, in.max[seg.span_axis] - d, W.hole_spacing_m)) {
          Aabb hole;
          hole.min.x() = x0 - 0.01;
          hole.max.x() = x1 + 0.01;
          const double n0 = seg.plate + seg.sign * (centre_n - 0.5 * W.hole_height_m);
          const double n1 = seg.plate + seg.sign * (centre_n + 0.5 * W.hole_height_m);
          hole.min[seg.normal_axis] = std::min(n0, n1);
          hole.max[seg.normal_axis] = std::max(n0, n1);
          hole.min[seg.span_axis] = s - 0.5 * W.hole_length_m;
          hole.max[seg.span_axis] = s + 0.5 * W.hole_length_m;
          seg_cuts.push_back(hole);
        }
      }
      add_structure_boxes({b}, Label::kWebFrame, seg_cuts);
    }
  }

  void anodes(const Aabb& in, const AnodeSpec& A, const std::vector<Longitudinal>& longs,
              const std::vector<double>& frames_x, const std::vector<Aabb>& keepouts) {
    // Candidate lanes: midway between floor longitudinals (or anywhere across the floor).
    std::vector<double> lanes;
    std::vector<double> floor_y;
    for (const Longitudinal& l : longs) {
      if (l.normal_axis == 2 && l.sign > 0) floor_y.push_back(l.lateral);
    }
    std::sort(floor_y.begin(), floor_y.end());
    for (std::size_t k = 0; k + 1 < floor_y.size(); ++k) lanes.push_back(0.5 * (floor_y[k] + floor_y[k + 1]));
    const double length = A.size_m.x();
    const double width = A.size_m.y();
    const double height = A.size_m.z();
    std::vector<Aabb> placed;
    for (int n = 0; n < A.per_compartment; ++n) {
      for (int attempt = 0; attempt < 20; ++attempt) {
        const double x = rng_.uniform(in.min.x() + 0.3, std::max(in.min.x() + 0.3, in.max.x() - 0.3 - length));
        double y = 0;
        if (!lanes.empty()) {
          const auto lane = static_cast<std::size_t>(rng_.uniform() * static_cast<double>(lanes.size()));
          y = lanes[std::min(lane, lanes.size() - 1)];
        } else {
          y = rng_.uniform(in.min.y() + 0.3, in.max.y() - 0.3);
        }
        const Aabb box{{x, y - 0.5 * width, in.min.z()}, {x + length, y + 0.5 * width, in.min.z() + height}};
        bool ok = true;
        for (double fx : frames_x) ok = ok && !(box.min.x() < fx + 0.1 && box.max.x() > fx - 0.1);
        for (const Aabb& k : keepouts) ok = ok && !box.overlaps(k);
        for (const Aabb& p : placed) ok = ok && !box.overlaps(p.expanded(0.05));
        if (!ok) continue;
        placed.push_back(box);
        g_.add_box(box, Label::kAnode);
        break;
      }
    }
  }

  const Scenario& s_;
  WorldGeometry& g_;
  Rng rng_;
  std::vector<Aabb> plate_boxes_;
  std::vector<bool> plate_floor_;
};

Status load_mesh(const MeshSpec& spec, WorldGeometry& g) {
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(
      spec.file.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices);
  if (scene == nullptr || scene->mNumMeshes == 0) {
    return Error{spec.file.string() + ": cannot read mesh: " + std::string(importer.GetErrorString())};
  }
  const double kDeg = std::numbers::pi / 180.0;
  const Eigen::Matrix3d rot = (Eigen::AngleAxisd(spec.rotation_rpy_deg.z() * kDeg, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(spec.rotation_rpy_deg.y() * kDeg, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(spec.rotation_rpy_deg.x() * kDeg, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
  std::size_t triangles = 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    auto vertex = [&](unsigned i) {
      const aiVector3D& v = mesh->mVertices[i];
      return Eigen::Vector3d(rot * (spec.scale * Eigen::Vector3d(v.x, v.y, v.z)) + spec.offset_m);
    };
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      g.add_triangle(vertex(face.mIndices[0]), vertex(face.mIndices[1]), vertex(face.mIndices[2]), spec.label);
      ++triangles;
    }
  }
  if (triangles == 0) return Error{spec.file.string() + ": the mesh has no triangles"};
  return {};
}

}  // namespace

std::vector<Aabb> subtract_box(const Aabb& box, const Aabb& cut) {
  if (!box.overlaps(cut)) return {box};
  std::vector<Aabb> out;
  Aabb rest = box;
  for (int axis = 0; axis < 3; ++axis) {
    if (cut.min[axis] > rest.min[axis]) {
      Aabb part = rest;
      part.max[axis] = cut.min[axis];
      out.push_back(part);
      rest.min[axis] = cut.min[axis];
    }
    if (cut.max[axis] < rest.max[axis]) {
      Aabb part = rest;
      part.min[axis] = cut.max[axis];
      out.push_back(part);
      rest.max[axis] = cut.max[axis];
    }
  }
  std::erase_if(out, degenerate);
  return out;
}

void WorldGeometry::add_piece(PieceKind kind, Label label, bool floor, const std::vector<Eigen::Vector3d>& vertices,
                              const std::vector<std::vector<std::uint32_t>>& faces, bool two_sided) {
  Piece piece;
  piece.kind = kind;
  piece.label = label;
  piece.floor = floor;
  piece.first_vertex = static_cast<std::uint32_t>(vertices_.size());
  piece.vertex_count = static_cast<std::uint32_t>(vertices.size());
  piece.first_face = static_cast<std::uint32_t>(faces_.size());
  piece.face_count = static_cast<std::uint32_t>(faces.size());
  piece.bounds = {vertices[0], vertices[0]};
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& v : vertices) {
    piece.bounds.min = piece.bounds.min.cwiseMin(v);
    piece.bounds.max = piece.bounds.max.cwiseMax(v);
    centroid += v;
  }
  centroid /= static_cast<double>(vertices.size());
  const auto piece_index = static_cast<std::uint32_t>(pieces_.size());
  for (const auto& local : faces) {
    Face face;
    face.piece = piece_index;
    face.count = static_cast<std::uint8_t>(local.size());
    face.two_sided = two_sided;
    for (std::size_t k = 0; k < local.size(); ++k) face.v[k] = piece.first_vertex + local[k];
    const Eigen::Vector3d& a = vertices[local[0]];
    const Eigen::Vector3d& b = vertices[local[1]];
    const Eigen::Vector3d& c = vertices[local[2]];
    Eigen::Vector3d n = (b - a).cross(c - a);
    Eigen::Vector3d face_centre = Eigen::Vector3d::Zero();
    for (auto idx : local) face_centre += vertices[idx];
    face_centre /= static_cast<double>(local.size());
    // Wind every face counter-clockwise seen from outside (convex piece: outside = away from centroid).
    if (!two_sided && n.dot(face_centre - centroid) < 0) {
      std::reverse(face.v.begin(), face.v.begin() + face.count);
      n = -n;
    }
    face.normal = n.normalized();
    const auto face_index = static_cast<std::uint32_t>(faces_.size());
    for (std::uint8_t k = 1; k + 1 < face.count; ++k) {
      triangles_.push_back({face.v[0], face.v[k], face.v[k + 1]});
      triangle_face_.push_back(face_index);
    }
    faces_.push_back(face);
  }
  vertices_.insert(vertices_.end(), vertices.begin(), vertices.end());
  pieces_.push_back(piece);
}

void WorldGeometry::add_box(const Aabb& box, Label label, bool floor) {
  if (degenerate(box)) return;
  std::vector<Eigen::Vector3d> v(8);
  for (std::uint32_t i = 0; i < 8; ++i) {
    v[i] = {(i & 1U) != 0 ? box.max.x() : box.min.x(), (i & 2U) != 0 ? box.max.y() : box.min.y(),
            (i & 4U) != 0 ? box.max.z() : box.min.z()};
  }
  // Each face lists its corners in cyclic order; add_piece orients them outward.
  add_piece(PieceKind::kBox, label, floor, v,
            {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}}, false);
}

void WorldGeometry::add_prism(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                              const Eigen::Vector3d& extrusion, Label label) {
  if ((b - a).cross(c - a).norm() < 1e-12 || extrusion.norm() < kMinExtentM) return;
  add_piece(PieceKind::kPrism, label, false, {a, b, c, a + extrusion, b + extrusion, c + extrusion},
            {{0, 1, 2}, {3, 4, 5}, {0, 1, 4, 3}, {1, 2, 5, 4}, {2, 0, 3, 5}}, false);
}

void WorldGeometry::add_triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                 Label label) {
  if ((b - a).cross(c - a).norm() < 1e-14) return;
  add_piece(PieceKind::kTriangle, label, false, {a, b, c}, {{0, 1, 2}}, true);
}

Aabb WorldGeometry::bounds() const {
  if (pieces_.empty()) return {};
  Aabb b = pieces_[0].bounds;
  for (const Piece& p : pieces_) {
    b.min = b.min.cwiseMin(p.bounds.min);
    b.max = b.max.cwiseMax(p.bounds.max);
  }
  return b;
}

double WorldGeometry::face_area(Label label) const {
  double area = 0;
  for (const Face& f : faces_) {
    if (pieces_[f.piece].label != label) continue;
    for (std::uint8_t k = 1; k + 1 < f.count; ++k) {
      area += 0.5 * (vertices_[f.v[k]] - vertices_[f.v[0]]).cross(vertices_[f.v[k + 1]] - vertices_[f.v[0]]).norm();
    }
  }
  return area;
}

std::uint64_t WorldGeometry::hash() const {
  Fnv1a64 h;
  for (const auto& v : vertices_) h.add(v.data(), 3 * sizeof(double));
  for (const auto& t : triangles_) h.add(t.data(), sizeof(t));
  for (const Piece& p : pieces_) {
    h.add_value(static_cast<std::uint8_t>(p.label));
    h.add_value(static_cast<std::uint8_t>(p.floor));
    h.add_value(p.first_vertex);
  }
  return h.value();
}

Result<WorldGeometry> build_world(const Scenario& scenario) {
  WorldGeometry g;
  if (scenario.generated_geometry) Generator(scenario, g).run();
  for (const MeshSpec& mesh : scenario.meshes) {
    if (Status st = load_mesh(mesh, g); !st.ok()) return st.error();
  }
  if (g.pieces().empty()) return Error{scenario.name + ": the scenario produced no geometry"};
  return g;
}

}  // namespace ballast::sim
