#include "sim/random_layout.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <utility>
#include <vector>

#include "sim/rng.hpp"

namespace ballast::sim {
namespace {

/// Rounded to centimetres: what the text holds is what is flown.
double cm(double v) { return std::round(v * 100.0) / 100.0; }

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", cm(v) + 0.0);  // + 0.0: no "-0.00"
  return buf;
}

std::string list(const std::vector<double>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + num(values[i]);
  return out + "]";
}

/// One of `options`, uniformly.
template <typename T, std::size_t N>
T pick(Rng& rng, const T (&options)[N]) {
  const auto i = static_cast<std::size_t>(rng.uniform() * static_cast<double>(N));
  return options[std::min(i, N - 1)];
}

struct Pair {
  int a = 0;
  int b = 0;
  double wall_m = 0.0;  ///< the shared wall's length
};

int find(std::vector<int>& parent, int x) {
  while (parent[static_cast<std::size_t>(x)] != x) x = parent[static_cast<std::size_t>(x)];
  return x;
}

}  // namespace

std::string random_layout_yaml(std::uint64_t seed, const RandomLayoutRanges& r) {
  Rng rng(derive_seed(seed, 0x4C41594FULL));  // "LAYO"
  const int rows = rng.uniform() < 0.5 ? 1 : 2;
  const int cols = rows == 1 ? (rng.uniform() < 0.5 ? 2 : 3) : 1 + static_cast<int>(std::min(2.0, rng.uniform() * 3.0));
  std::vector<double> lengths(static_cast<std::size_t>(cols));
  std::vector<double> widths(static_cast<std::size_t>(rows));
  for (double& v : lengths) v = cm(rng.uniform(r.length_min_m, r.length_max_m));
  for (double& v : widths) v = cm(rng.uniform(r.width_min_m, r.width_max_m));
  const double height = cm(rng.uniform(r.height_min_m, r.height_max_m));
  const auto id = [cols](int row, int col) { return row * cols + col; };

  // Neighbour pairs in a random order (Fisher–Yates), a spanning tree first, then extra pairs.
  std::vector<Pair> pairs;
  for (int row = 0; row < rows; ++row) {
    for (int col = 0; col < cols; ++col) {
      if (col + 1 < cols) pairs.push_back({id(row, col), id(row, col + 1), widths[static_cast<std::size_t>(row)]});
      if (row + 1 < rows) pairs.push_back({id(row, col), id(row + 1, col), lengths[static_cast<std::size_t>(col)]});
    }
  }
  for (std::size_t i = pairs.size(); i > 1; --i) {
    const auto j =
        static_cast<std::size_t>(std::min(rng.uniform() * static_cast<double>(i), static_cast<double>(i - 1)));
    std::swap(pairs[i - 1], pairs[j]);
  }
  std::vector<int> parent(static_cast<std::size_t>(rows * cols));
  std::iota(parent.begin(), parent.end(), 0);
  std::string openings;
  for (const Pair& p : pairs) {
    const int ra = find(parent, p.a);
    const int rb = find(parent, p.b);
    const bool tree = ra != rb;
    if (!tree && rng.uniform() >= r.extra_opening_probability) continue;
    parent[static_cast<std::size_t>(ra)] = rb;
    char line[256];
    if (rng.uniform() < r.large_opening_probability) {
      const double w = rng.uniform(1.2, std::min(2.0, p.wall_m - 0.6));
      const double h = rng.uniform(1.4, std::min(2.2, height - 0.5));
      std::snprintf(line, sizeof line,
                    "  - {between: [K%d, K%d], type: large, width_m: %s, height_m: %s, sill_m: 0.30, "
                    "corner_radius_m: 0.20}\n",
                    p.a + 1, p.b + 1, num(w).c_str(), num(h).c_str());
    } else {
      const double w = pick(rng, {0.5, 0.55, 0.6, 0.65, 0.7});
      const double h = pick(rng, {0.7, 0.8, 1.0, 1.3});
      const double sill = rng.uniform(0.4, std::min(0.8, height - h - 0.6));
      // Off the wall's centre by up to what leaves 1 m of wall beside it (on the centre where the wall is shorter).
      const double max_offset = std::max(0.0, 0.5 * p.wall_m - 0.5 * w - 1.0);
      const double offset = rng.uniform(-max_offset, max_offset);
      std::snprintf(line, sizeof line,
                    "  - {between: [K%d, K%d], type: manhole, width_m: %s, height_m: %s, sill_m: %s, "
                    "corner_radius_m: 0.10, offset_m: %s}\n",
                    p.a + 1, p.b + 1, num(w).c_str(), num(h).c_str(), num(sill).c_str(), num(offset).c_str());
    }
    openings += line;
  }

  std::string out;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "# A random layout of our own (ballast-sim random --seed %" PRIu64
                "; docs/scenarios.md \"Random layouts\").\n"
                "name: random-%" PRIu64 "\nseed: %" PRIu64 "\ncompartments:\n  grid:\n    rows: %d\n    cols: %d\n",
                seed, seed, seed, rows, cols);
  out += buf;
  out += "    col_lengths_m: " + list(lengths) + "\n    row_widths_m: " + list(widths) +
         "\n    height_m: " + num(height) + "\n    plate_thickness_m: 0.02\nopenings:\n" + openings;
  const char* profile = rng.uniform() < 0.5 ? "L" : "bulb";
  // One draw per statement, in a fixed order: the order a function's arguments are evaluated in is unspecified.
  const int anodes = 1 + static_cast<int>(std::min(3.0, rng.uniform() * 4.0));
  const double stiffener_spacing = rng.uniform(0.7, 1.0);
  const double web_depth = rng.uniform(0.35, 0.6);
  const double web_spacing = rng.uniform(2.0, 2.8);
  const double longitudinal_spacing = rng.uniform(0.6, 0.9);
  std::snprintf(
      buf, sizeof buf,
      "structure:\n  longitudinals: {spacing_m: %s, profile: %s}\n  web_frames: {spacing_m: %s, depth_m: %s}\n"
      "  brackets: {}\n  stiffeners: {spacing_m: %s}\n  anodes: {per_compartment: %d}\n",
      num(longitudinal_spacing).c_str(), profile, num(web_spacing).c_str(), num(web_depth).c_str(),
      num(stiffener_spacing).c_str(), anodes);
  out += buf;
  const double start_x = rng.uniform(0.9, lengths[0] - 0.9);
  const double start_y = rng.uniform(0.9, widths[0] - 0.9);
  const int start_yaw = static_cast<int>(std::lround(rng.uniform(-180.0, 180.0)));
  const double delta_max = rng.uniform() < 0.5 ? 1.25 : 1.5;
  const double speed = rng.uniform() < 0.5 ? 0.85 : 1.0;
  const bool capped = height > r.cap_min_height_m && rng.uniform() < r.cap_probability;
  std::snprintf(buf, sizeof buf,
                "mission:\n  start_position_m: [%s, %s, 1.00]\n  start_yaw_deg: %d\n  delta_min_m: 0.5\n"
                "  delta_max_m: %s\n  nominal_speed_mps: %s\n%s",
                num(start_x).c_str(), num(start_y).c_str(), start_yaw, num(delta_max).c_str(), num(speed).c_str(),
                capped ? "  max_flight_height_m: 3.0\n" : "");
  out += buf;
  std::string errors;
  for (int c = 0; c < rows * cols; ++c) {
    if (rng.uniform() >= r.prior_error_probability) continue;
    const double ex = rng.uniform(-0.3, 0.3);
    const double ey = rng.uniform(-0.3, 0.3);
    const double ez = rng.uniform(-0.1, 0.1);
    const double sx = rng.uniform(0.9, 1.1);
    const double sy = rng.uniform(0.9, 1.1);
    const double sz = rng.uniform(0.95, 1.05);
    std::snprintf(buf, sizeof buf,
                  "    - {compartment: K%d, centre_offset_m: [%s, %s, %s], size_scale: [%s, %s, %s]}\n", c + 1,
                  num(ex).c_str(), num(ey).c_str(), num(ez).c_str(), num(sx).c_str(), num(sy).c_str(), num(sz).c_str());
    errors += buf;
  }
  if (!errors.empty()) out += "  blueprint_errors:\n" + errors;
  out += "sensors:\n  lidar: {columns: 512}\n";
  return out;
}

}  // namespace ballast::sim
