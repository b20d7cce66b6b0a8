#include "mission/map/esdf.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace ballast::map {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kInfF = std::numeric_limits<float>::infinity();
}  // namespace

Result<Esdf> Esdf::create(const GridGeometry& grid, std::size_t max_box_voxels) {
  if (max_box_voxels == 0) return Error{"esdf: max_box_voxels must be > 0"};
  Esdf e;
  e.grid_ = grid;
  e.dist_.assign(std::min(max_box_voxels, grid.voxel_count()), 0.0F);
  const auto line = static_cast<std::size_t>(std::max({grid.dims().x, grid.dims().y, grid.dims().z}));
  e.f_.assign(line, 0.0);
  e.d_.assign(line, 0.0);
  e.z_.assign(line + 1, 0.0);
  e.v_.assign(line, 0);
  return e;
}

Status Esdf::compute(const VoxelMap& map, const Aabb& box_world, const EsdfOptions& options) {
  return compute(map, map.grid().index_box_of(box_world), options);
}

// Lower envelope of the parabolas (q − v)² + f(v) over the finite samples of f_[0, n) → d_ (FH 2012, Alg. 1).
void Esdf::transform_line(std::size_t n) {
  std::int32_t k = -1;
  for (std::size_t qi = 0; qi < n; ++qi) {
    const double fq = f_[qi];
    if (fq == kInf) continue;
    const auto q = static_cast<double>(qi);
    if (k < 0) {
      k = 0;
      v_[0] = static_cast<std::int32_t>(qi);
      z_[0] = -kInf;
      z_[1] = kInf;
      continue;
    }
    // z_[0] = −inf, so the loop stops at k = 0 at the latest (s is finite: q > v_k).
    double s = 0.0;
    for (;;) {
      const std::size_t kk = static_cast<std::size_t>(k);
      const auto vk = static_cast<double>(v_[kk]);
      s = ((fq + q * q) - (f_[static_cast<std::size_t>(v_[kk])] + vk * vk)) / (2.0 * q - 2.0 * vk);
      if (s > z_[kk]) break;
      --k;
    }
    ++k;
    v_[static_cast<std::size_t>(k)] = static_cast<std::int32_t>(qi);
    z_[static_cast<std::size_t>(k)] = s;
    z_[static_cast<std::size_t>(k) + 1] = kInf;
  }
  if (k < 0) {
    std::fill(d_.begin(), d_.begin() + static_cast<std::ptrdiff_t>(n), kInf);
    return;
  }
  std::size_t j = 0;
  for (std::size_t qi = 0; qi < n; ++qi) {
    const auto q = static_cast<double>(qi);
    while (z_[j + 1] < q) ++j;
    const double dv = q - v_[j];
    d_[qi] = dv * dv + f_[static_cast<std::size_t>(v_[j])];
  }
}

Status Esdf::compute(const VoxelMap& map, const IndexBox& requested, const EsdfOptions& options) {
  if (!(map.grid() == grid_)) return Error{"esdf: the map has another lattice than the one the ESDF was created for"};
  const IndexBox box = requested.intersected(map.grid().full_box());
  if (box.empty()) return Error{"esdf: the requested box does not overlap the map"};
  if (box.voxel_count() > dist_.size()) {
    std::ostringstream msg;
    msg << "esdf: box of " << box.voxel_count() << " voxels exceeds the capacity of " << dist_.size() << " voxels";
    return Error{msg.str()};
  }
  box_ = box;
  const Index3 dims = box.dims();
  const auto nx = static_cast<std::size_t>(dims.x);
  const auto ny = static_cast<std::size_t>(dims.y);
  const auto nz = static_cast<std::size_t>(dims.z);
  dims_x_ = nx;
  dims_y_ = ny;
  const std::uint8_t* state = map.state_bytes().data();
  const GridGeometry& g = map.grid();

  // Pass 1, along x: squared 1-D distance to the nearest obstacle of the row (two sweeps).
  obstacles_ = 0;
  for (std::size_t z = 0; z < nz; ++z) {
    for (std::size_t y = 0; y < ny; ++y) {
      const std::uint8_t* row = state + g.linear({box.min.x, box.min.y + static_cast<std::int32_t>(y),
                                                  box.min.z + static_cast<std::int32_t>(z)});
      float* out = dist_.data() + nx * (y + ny * z);
      double run = kInf;
      for (std::size_t x = 0; x < nx; ++x) {
        const std::uint8_t s = row[x];
        const bool obstacle =
            (s & VoxelMap::kStateOccupied) != 0 || (options.unknown_is_occupied && (s & VoxelMap::kStateKnown) == 0);
        if (obstacle) {
          run = 0.0;
          ++obstacles_;
        } else {
          run += 1.0;
        }
        out[x] = static_cast<float>(run);
      }
      run = kInf;
      for (std::size_t x = nx; x-- > 0;) {
        run = out[x] == 0.0F ? 0.0 : run + 1.0;
        const double best = std::min(static_cast<double>(out[x]), run);
        out[x] = best == kInf ? kInfF : static_cast<float>(best * best);
      }
    }
  }
  // Pass 2, along y; pass 3, along z: parabola envelopes over the previous pass.
  auto pass = [&](std::size_t n, std::size_t stride, std::size_t lines_outer, std::size_t outer_stride,
                  std::size_t lines_inner, std::size_t inner_stride) {
    for (std::size_t a = 0; a < lines_outer; ++a) {
      for (std::size_t b = 0; b < lines_inner; ++b) {
        float* line = dist_.data() + a * outer_stride + b * inner_stride;
        for (std::size_t i = 0; i < n; ++i) f_[i] = static_cast<double>(line[i * stride]);
        transform_line(n);
        for (std::size_t i = 0; i < n; ++i) line[i * stride] = d_[i] == kInf ? kInfF : static_cast<float>(d_[i]);
      }
    }
  };
  pass(ny, nx, nz, nx * ny, nx, 1);  // lines along y: for each z, each x
  pass(nz, nx * ny, ny, nx, nx, 1);  // lines along z: for each y, each x
  const auto res = static_cast<float>(g.resolution_m());
  for (std::size_t i = 0; i < box.voxel_count(); ++i) {
    const float sq = dist_[i];
    dist_[i] = sq == kInfF ? kInfF : std::sqrt(sq) * res;
  }
  return {};
}

Esdf::Sample Esdf::sample(const Eigen::Vector3d& p_world_m) const {
  Sample out;
  if (box_.empty() || !p_world_m.allFinite()) return out;
  // Grid coordinates relative to voxel centres.
  const Eigen::Vector3d g = grid_.to_grid(p_world_m);
  const Index3 d = box_.dims();
  const double lo[3] = {static_cast<double>(box_.min.x), static_cast<double>(box_.min.y),
                        static_cast<double>(box_.min.z)};
  const std::int32_t n[3] = {d.x, d.y, d.z};
  std::int32_t i0[3];
  std::int32_t i1[3];
  double t[3];
  for (int k = 0; k < 3; ++k) {
    const double local_g = g[k] - lo[k];
    if (!(local_g >= 0.0 && local_g <= n[k])) return out;  // outside the box
    const double c = local_g - 0.5;                        // 0 at the first voxel centre
    const double base = std::floor(c);
    t[k] = c - base;
    i0[k] = std::clamp(static_cast<std::int32_t>(base), 0, n[k] - 1);
    i1[k] = std::clamp(static_cast<std::int32_t>(base) + 1, 0, n[k] - 1);
    if (i0[k] == i1[k]) t[k] = 0.0;
  }
  out.valid = true;
  double c[2][2][2];
  for (int a = 0; a < 2; ++a) {
    for (int b = 0; b < 2; ++b) {
      for (int e = 0; e < 2; ++e) {
        const std::size_t idx = static_cast<std::size_t>(a ? i1[0] : i0[0]) +
                                dims_x_ * (static_cast<std::size_t>(b ? i1[1] : i0[1]) +
                                           dims_y_ * static_cast<std::size_t>(e ? i1[2] : i0[2]));
        c[a][b][e] = static_cast<double>(dist_[idx]);
        if (!std::isfinite(c[a][b][e])) {
          out.distance_m = std::numeric_limits<double>::infinity();
          return out;
        }
      }
    }
  }
  const double tx = t[0], ty = t[1], tz = t[2];
  auto lerp = [](double u, double v, double w) { return u + (v - u) * w; };
  // Interpolate along x, then y, then z; derivatives of the same trilinear polynomial.
  const double c00 = lerp(c[0][0][0], c[1][0][0], tx), c10 = lerp(c[0][1][0], c[1][1][0], tx);
  const double c01 = lerp(c[0][0][1], c[1][0][1], tx), c11 = lerp(c[0][1][1], c[1][1][1], tx);
  const double c0 = lerp(c00, c10, ty), c1 = lerp(c01, c11, ty);
  out.distance_m = lerp(c0, c1, tz);
  const double dx00 = c[1][0][0] - c[0][0][0], dx10 = c[1][1][0] - c[0][1][0];
  const double dx01 = c[1][0][1] - c[0][0][1], dx11 = c[1][1][1] - c[0][1][1];
  const double gx = lerp(lerp(dx00, dx10, ty), lerp(dx01, dx11, ty), tz);
  const double gy = lerp(c10 - c00, c11 - c01, tz);
  const double gz = c1 - c0;
  const double inv_res = grid_.inv_resolution();
  // A clamped axis (i0 == i1) has no slope in the interpolant.
  out.gradient = Eigen::Vector3d(i0[0] == i1[0] ? 0.0 : gx * inv_res, i0[1] == i1[1] ? 0.0 : gy * inv_res,
                                 i0[2] == i1[2] ? 0.0 : gz * inv_res);
  return out;
}

}  // namespace ballast::map
