#include "sim/collision.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <Eigen/Geometry>

namespace ballast::sim {
namespace {

using Vec = Eigen::Vector3d;

struct SupportPoint {
  Vec w;  // a - b
  Vec a;  // on the hull
};

struct Simplex {
  std::array<SupportPoint, 4> p;
  std::array<double, 4> lambda{};
  int n = 0;
};

// Closest point to the origin on the simplex; reduces it to the sub-simplex that holds the point and
// sets the barycentric weights. Returns false when the origin is inside a full tetrahedron.
bool closest_on_simplex(Simplex& s, Vec& v);

void keep(Simplex& s, std::initializer_list<int> indices, std::initializer_list<double> weights) {
  std::array<SupportPoint, 4> p = s.p;
  int k = 0;
  auto w = weights.begin();
  for (int i : indices) {
    s.p[static_cast<std::size_t>(k)] = p[static_cast<std::size_t>(i)];
    s.lambda[static_cast<std::size_t>(k)] = *w++;
    ++k;
  }
  s.n = k;
}

Vec combine(const Simplex& s) {
  Vec v = Vec::Zero();
  for (int i = 0; i < s.n; ++i) v += s.lambda[static_cast<std::size_t>(i)] * s.p[static_cast<std::size_t>(i)].w;
  return v;
}

void closest_segment(Simplex& s, int ia, int ib) {
  const Vec& a = s.p[static_cast<std::size_t>(ia)].w;
  const Vec& b = s.p[static_cast<std::size_t>(ib)].w;
  const Vec ab = b - a;
  const double denom = ab.squaredNorm();
  const double t = denom > 0 ? -a.dot(ab) / denom : 0.0;
  if (t <= 0) {
    keep(s, {ia}, {1.0});
  } else if (t >= 1) {
    keep(s, {ib}, {1.0});
  } else {
    keep(s, {ia, ib}, {1.0 - t, t});
  }
}

// Ericson §5.1.5 with P at the origin.
void closest_triangle(Simplex& s, int ia, int ib, int ic) {
  const Vec& a = s.p[static_cast<std::size_t>(ia)].w;
  const Vec& b = s.p[static_cast<std::size_t>(ib)].w;
  const Vec& c = s.p[static_cast<std::size_t>(ic)].w;
  const Vec ab = b - a;
  const Vec ac = c - a;
  const Vec ap = -a;
  const double d1 = ab.dot(ap);
  const double d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return keep(s, {ia}, {1.0});
  const Vec bp = -b;
  const double d3 = ab.dot(bp);
  const double d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return keep(s, {ib}, {1.0});
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return keep(s, {ia, ib}, {1.0 - v, v});
  }
  const Vec cp = -c;
  const double d5 = ab.dot(cp);
  const double d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return keep(s, {ic}, {1.0});
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return keep(s, {ia, ic}, {1.0 - w, w});
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return keep(s, {ib, ic}, {1.0 - w, w});
  }
  const double sum = va + vb + vc;
  if (!(sum > 0)) return closest_segment(s, ia, ib);  // degenerate (collinear) triangle
  const double v = vb / sum;
  const double w = vc / sum;
  keep(s, {ia, ib, ic}, {1.0 - v - w, v, w});
}

bool closest_on_simplex(Simplex& s, Vec& v) {
  switch (s.n) {
    case 1:
      s.lambda[0] = 1.0;
      break;
    case 2:
      closest_segment(s, 0, 1);
      break;
    case 3:
      closest_triangle(s, 0, 1, 2);
      break;
    default: {
      // Tetrahedron: test each face whose plane separates the origin from the opposite vertex.
      const std::array<std::array<int, 4>, 4> faces = {
          std::array<int, 4>{0, 1, 2, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {1, 3, 2, 0}};
      bool outside_any = false;
      double best = 1e300;
      Simplex best_s = s;
      for (const auto& f : faces) {
        const Vec& a = s.p[static_cast<std::size_t>(f[0])].w;
        const Vec n = (s.p[static_cast<std::size_t>(f[1])].w - a).cross(s.p[static_cast<std::size_t>(f[2])].w - a);
        const double sign_origin = n.dot(-a);
        const double sign_opposite = n.dot(s.p[static_cast<std::size_t>(f[3])].w - a);
        const bool degenerate = std::abs(sign_opposite) <= 1e-15 * (1.0 + n.squaredNorm());
        if (!degenerate && sign_origin * sign_opposite >= 0) continue;  // origin on the inner side
        outside_any = true;
        Simplex t = s;
        closest_triangle(t, f[0], f[1], f[2]);
        const double d = combine(t).squaredNorm();
        if (d < best) {
          best = d;
          best_s = t;
        }
      }
      if (!outside_any) return false;
      s = best_s;
      break;
    }
  }
  v = combine(s);
  return true;
}

Vec support_hull(const Vec* vertices, std::size_t count, const Vec& d) {
  std::size_t best = 0;
  double best_dot = vertices[0].dot(d);
  for (std::size_t i = 1; i < count; ++i) {
    const double dot = vertices[i].dot(d);
    if (dot > best_dot) {
      best_dot = dot;
      best = i;
    }
  }
  return vertices[best];
}

Vec support_box(const OrientedBox& box, const Vec& d) {
  Vec p = box.centre;
  for (int i = 0; i < 3; ++i) {
    const Vec axis = box.axes.col(i);
    p += (axis.dot(d) >= 0 ? box.half_size[i] : -box.half_size[i]) * axis;
  }
  return p;
}

double aabb_distance(const Aabb& a, const Aabb& b) {
  const Vec gap = (a.min - b.max).cwiseMax(b.min - a.max).cwiseMax(0.0);
  return gap.norm();
}

}  // namespace

Aabb OrientedBox::bounds() const {
  const Vec extent = axes.cwiseAbs() * half_size;
  return {centre - extent, centre + extent};
}

double convex_box_distance(const Vec* vertices, std::size_t count, const OrientedBox& box, Vec* closest_on_hull) {
  Vec hull_centre = Vec::Zero();
  for (std::size_t i = 0; i < count; ++i) hull_centre += vertices[i];
  hull_centre /= static_cast<double>(count);
  Vec d = hull_centre - box.centre;
  if (d.squaredNorm() < 1e-24) d = Vec::UnitX();
  auto support = [&](const Vec& dir) {
    const Vec a = support_hull(vertices, count, dir);
    return SupportPoint{a - support_box(box, -dir), a};
  };
  Simplex s;
  s.p[0] = support(-d);
  s.n = 1;
  s.lambda[0] = 1.0;
  Vec v = s.p[0].w;
  double dist2 = v.squaredNorm();
  for (int iteration = 0; iteration < 64; ++iteration) {
    if (dist2 < 1e-24) {
      dist2 = 0;
      break;
    }
    const SupportPoint w = support(-v);
    // Converged: the new support point brings the hull no closer to the origin.
    if (dist2 - v.dot(w.w) <= 1e-12 * std::max(dist2, 1e-12)) break;
    bool duplicate = false;
    for (int i = 0; i < s.n; ++i)
      duplicate = duplicate || (s.p[static_cast<std::size_t>(i)].w - w.w).squaredNorm() < 1e-24;
    if (duplicate) break;
    s.p[static_cast<std::size_t>(s.n++)] = w;
    Vec next;
    if (!closest_on_simplex(s, next)) {
      dist2 = 0;
      break;
    }
    const double next2 = next.squaredNorm();
    if (next2 >= dist2) break;  // numerical stall: keep the best so far
    v = next;
    dist2 = next2;
  }
  if (closest_on_hull != nullptr) {
    Vec a = Vec::Zero();
    for (int i = 0; i < s.n; ++i) a += s.lambda[static_cast<std::size_t>(i)] * s.p[static_cast<std::size_t>(i)].a;
    *closest_on_hull = a;
  }
  return std::sqrt(dist2);
}

CollisionWorld::CollisionWorld(const WorldGeometry& geometry, double cell_m) : geometry_(&geometry), cell_m_(cell_m) {
  const Aabb bounds = geometry.bounds().expanded(cell_m);
  origin_ = bounds.min;
  // Keep the grid to a few million cells even for a large mesh.
  Vec extent = bounds.size();
  while ((extent / cell_m_).prod() > 4.0e6) cell_m_ *= 1.5;
  for (int k = 0; k < 3; ++k) dims_[k] = std::max(1, static_cast<int>(std::ceil(extent[k] / cell_m_)));
  const auto cells =
      static_cast<std::size_t>(dims_.x()) * static_cast<std::size_t>(dims_.y()) * static_cast<std::size_t>(dims_.z());
  std::vector<std::uint32_t> counts(cells + 1, 0);
  auto for_cells = [&](const Aabb& b, auto&& fn) {
    const Eigen::Vector3i lo = cell_of(b.min);
    const Eigen::Vector3i hi = cell_of(b.max);
    for (int z = lo.z(); z <= hi.z(); ++z)
      for (int y = lo.y(); y <= hi.y(); ++y)
        for (int x = lo.x(); x <= hi.x(); ++x)
          fn((static_cast<std::size_t>(z) * static_cast<std::size_t>(dims_.y()) + static_cast<std::size_t>(y)) *
                 static_cast<std::size_t>(dims_.x()) +
             static_cast<std::size_t>(x));
  };
  const auto& pieces = geometry.pieces();
  for (const Piece& p : pieces) for_cells(p.bounds, [&](std::size_t c) { ++counts[c + 1]; });
  for (std::size_t c = 0; c < cells; ++c) counts[c + 1] += counts[c];
  cell_start_ = counts;
  cell_items_.assign(cell_start_.back(), 0);
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::uint32_t i = 0; i < pieces.size(); ++i) {
    for_cells(pieces[i].bounds, [&](std::size_t c) { cell_items_[fill[c]++] = i; });
  }
}

Eigen::Vector3i CollisionWorld::cell_of(const Vec& p) const {
  Eigen::Vector3i c;
  for (int k = 0; k < 3; ++k) {
    c[k] = std::clamp(static_cast<int>(std::floor((p[k] - origin_[k]) / cell_m_)), 0, dims_[k] - 1);
  }
  return c;
}

CollisionWorld::Query CollisionWorld::nearest(const OrientedBox& box, double search_m) const {
  Query q;
  q.distance_m = search_m;
  const Aabb box_bounds = box.bounds();
  const Aabb search = box_bounds.expanded(search_m);
  const Eigen::Vector3i lo = cell_of(search.min);
  const Eigen::Vector3i hi = cell_of(search.max);
  const auto& pieces = geometry_->pieces();
  const auto& vertices = geometry_->vertices();
  for (int z = lo.z(); z <= hi.z(); ++z) {
    for (int y = lo.y(); y <= hi.y(); ++y) {
      for (int x = lo.x(); x <= hi.x(); ++x) {
        const std::size_t c =
            (static_cast<std::size_t>(z) * static_cast<std::size_t>(dims_.y()) + static_cast<std::size_t>(y)) *
                static_cast<std::size_t>(dims_.x()) +
            static_cast<std::size_t>(x);
        for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
          const std::uint32_t index = cell_items_[k];
          const Piece& p = pieces[index];
          // Visit each piece once: in the first cell shared by its range and the query's.
          const Eigen::Vector3i first = cell_of(p.bounds.min).cwiseMax(lo);
          if (first.x() != x || first.y() != y || first.z() != z) continue;
          if (aabb_distance(p.bounds, box_bounds) >= q.distance_m) continue;
          Vec closest;
          const double d = convex_box_distance(&vertices[p.first_vertex], p.vertex_count, box, &closest);
          if (d < q.distance_m) {
            q.distance_m = d;
            q.piece = index;
            q.point_world = closest;
          }
        }
      }
    }
  }
  return q;
}

}  // namespace ballast::sim

namespace ballast::sim {

bool CollisionWorld::inside_solid(const Eigen::Vector3d& p) const {
  const Eigen::Vector3i c3 = cell_of(p);
  const std::size_t c =
      (static_cast<std::size_t>(c3.z()) * static_cast<std::size_t>(dims_.y()) + static_cast<std::size_t>(c3.y())) *
          static_cast<std::size_t>(dims_.x()) +
      static_cast<std::size_t>(c3.x());
  const auto& pieces = geometry_->pieces();
  const auto& faces = geometry_->faces();
  const auto& vertices = geometry_->vertices();
  for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) {
    const Piece& piece = pieces[cell_items_[k]];
    if (piece.kind == PieceKind::kTriangle || !piece.bounds.contains(p)) continue;
    bool inside = true;
    for (std::uint32_t f = piece.first_face; f < piece.first_face + piece.face_count && inside; ++f) {
      inside = faces[f].normal.dot(p - vertices[faces[f].v[0]]) < -1e-9;
    }
    if (inside) return true;
  }
  return false;
}

}  // namespace ballast::sim
