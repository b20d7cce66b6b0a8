#include "mission/explore/path_ops.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace ballast::mission {
namespace {

bool segment_free(const map::VoxelMap& map, const map::RobotBox& robot, const Eigen::Vector3d& a,
                  const Eigen::Vector3d& b) {
  return map::segment_collision(map, a, b, robot) == map::CollisionStatus::kFree;
}

}  // namespace

double dtw_distance(std::span<const Eigen::Vector3d> a, std::span<const Eigen::Vector3d> b, std::span<double> scratch) {
  if (a.empty() && b.empty()) return 0.0;
  if (a.empty() || b.empty()) return std::numeric_limits<double>::infinity();
  const std::size_t m = b.size();
  assert(scratch.size() >= 2 * (m + 1));
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double* prev = scratch.data();
  double* cur = scratch.data() + (m + 1);
  // prev[j] = D(i−1, j), cur[j] = D(i, j) with D(0, 0) = 0 and D(0, j>0) = D(i>0, 0) = +inf.
  prev[0] = 0.0;
  for (std::size_t j = 1; j <= m; ++j) prev[j] = kInf;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = kInf;
    for (std::size_t j = 1; j <= m; ++j) {
      const double cost = (a[i - 1] - b[j - 1]).norm();
      cur[j] = cost + std::min({prev[j], cur[j - 1], prev[j - 1]});
    }
    std::swap(prev, cur);
  }
  return prev[m];
}

double polyline_length_m(std::span<const Eigen::Vector3d> polyline) {
  double length = 0.0;
  for (std::size_t i = 1; i < polyline.size(); ++i) length += (polyline[i] - polyline[i - 1]).norm();
  return length;
}

std::size_t resample_polyline(std::span<const Eigen::Vector3d> polyline, double step_m,
                              std::span<Eigen::Vector3d> out) {
  assert(step_m > 0.0);
  if (polyline.empty()) return 0;
  std::size_t n = 0;
  auto emit = [&](const Eigen::Vector3d& p) {
    if (n < out.size()) out[n] = p;
    ++n;
  };
  emit(polyline.front());
  double next_s = step_m;  // arc length of the next sample
  double s0 = 0.0;         // arc length at the start of the current segment
  for (std::size_t i = 1; i < polyline.size(); ++i) {
    const Eigen::Vector3d d = polyline[i] - polyline[i - 1];
    const double len = d.norm();
    // Samples strictly inside the polyline; the end point is emitted once at the end. A sample within 1 µm of
    // the end would duplicate it.
    while (next_s < s0 + len - 1e-6) {
      emit(polyline[i - 1] + d * ((next_s - s0) / len));
      next_s += step_m;
    }
    s0 += len;
  }
  if (s0 > 0.0) emit(polyline.back());
  return n;
}

double direction_similarity(std::span<const Eigen::Vector3d> sigma, const Eigen::Vector3d& direction, double step_m,
                            std::span<Eigen::Vector3d> points, std::span<double> scratch) {
  const double length = polyline_length_m(sigma);
  const double dir_norm = direction.norm();
  if (sigma.size() < 2 || length < 1e-3 || !(dir_norm > 1e-9) || !std::isfinite(dir_norm)) return 0.0;
  // Samples that fit both buffers: half of `points` each for σ and σ_e, and the two DTW rows.
  const std::size_t capacity = std::min(points.size() / 2, scratch.size() / 2 - 1);
  if (capacity < 2) return 0.0;
  double step = step_m;
  if (std::ceil(length / step) + 1.0 > static_cast<double>(capacity)) {
    step = length / static_cast<double>(capacity - 1) * (1.0 + 1e-9);
  }
  const std::span<Eigen::Vector3d> path_samples = points.first(capacity);
  std::size_t n = resample_polyline(sigma, step, path_samples);
  n = std::min(n, capacity);
  // The reference: the same arc lengths along the straight line from σ's first point.
  const Eigen::Vector3d u = direction / dir_norm;
  const std::span<Eigen::Vector3d> reference = points.subspan(capacity, n);
  for (std::size_t k = 0; k < n; ++k) {
    const double s = k + 1 == n ? length : std::min(length, step * static_cast<double>(k));
    reference[k] = sigma.front() + s * u;
  }
  const double dtw = dtw_distance(path_samples.first(n), reference, scratch);
  return dtw / (length * length);
}

double exploration_gain(std::span<const double> vertex_gains, std::span<const double> distance_along_m,
                        double similarity_z, double zeta, double mu_per_m) {
  assert(vertex_gains.size() == distance_along_m.size());
  double sum = 0.0;
  for (std::size_t j = 0; j < vertex_gains.size(); ++j)
    sum += vertex_gains[j] * std::exp(-mu_per_m * distance_along_m[j]);
  return std::exp(-zeta * similarity_z) * sum;
}

std::size_t truncate_polyline(std::span<const Eigen::Vector3d> polyline, double max_length_m,
                              std::span<Eigen::Vector3d> out) {
  if (polyline.empty()) return 0;
  std::size_t n = 0;
  auto emit = [&](const Eigen::Vector3d& p) {
    if (n < out.size()) out[n] = p;
    ++n;
  };
  emit(polyline.front());
  double s = 0.0;
  for (std::size_t i = 1; i < polyline.size(); ++i) {
    const Eigen::Vector3d d = polyline[i] - polyline[i - 1];
    const double len = d.norm();
    if (s + len <= max_length_m) {
      emit(polyline[i]);
      s += len;
      continue;
    }
    const double t = len > 0.0 ? (max_length_m - s) / len : 0.0;
    if (t > 1e-9) emit(polyline[i - 1] + t * d);
    break;
  }
  return n;
}

std::size_t shortcut_polyline(const map::VoxelMap& map, const map::RobotBox& robot,
                              std::span<const Eigen::Vector3d> polyline, std::span<Eigen::Vector3d> out) {
  const std::size_t n = polyline.size();
  if (n == 0) return 0;
  assert(out.size() >= n);
  std::size_t count = 0;
  std::size_t i = 0;
  out[count++] = polyline[0];
  while (i + 1 < n) {
    // The farthest j > i with a free straight segment; i + 1 always qualifies by the precondition.
    std::size_t next = i + 1;
    for (std::size_t j = n - 1; j > i + 1; --j) {
      if (segment_free(map, robot, polyline[i], polyline[j])) {
        next = j;
        break;
      }
    }
    out[count++] = polyline[next];
    i = next;
  }
  return count;
}

std::size_t smooth_corners(const map::VoxelMap& map, const map::RobotBox& robot,
                           std::span<const Eigen::Vector3d> polyline, double cut_fraction,
                           std::span<Eigen::Vector3d> out) {
  const std::size_t n = polyline.size();
  if (n == 0) return 0;
  assert(out.size() >= 2 * n);
  const double f = std::clamp(cut_fraction, 1e-6, 0.5);
  std::size_t count = 0;
  out[count++] = polyline[0];
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const Eigen::Vector3d& a = polyline[i - 1];
    const Eigen::Vector3d& b = polyline[i];
    const Eigen::Vector3d& c = polyline[i + 1];
    const Eigen::Vector3d q = b + f * (a - b);
    const Eigen::Vector3d r = b + f * (c - b);
    // The pieces out[last]→q and r→c lie on the free segments a–b and b–c (f ≤ 0.5 keeps the points of
    // neighbouring corners in order), so only the new chord q–r needs a check.
    if (segment_free(map, robot, q, r)) {
      out[count++] = q;
      out[count++] = r;
    } else {
      out[count++] = b;
    }
  }
  if (n > 1) out[count++] = polyline[n - 1];
  return count;
}

bool polyline_free(const map::VoxelMap& map, const map::RobotBox& robot, std::span<const Eigen::Vector3d> polyline) {
  if (polyline.size() == 1) {
    return map::box_collision(map, polyline[0], robot) == map::CollisionStatus::kFree;
  }
  for (std::size_t i = 1; i < polyline.size(); ++i) {
    if (!segment_free(map, robot, polyline[i - 1], polyline[i])) return false;
  }
  return true;
}

}  // namespace ballast::mission
