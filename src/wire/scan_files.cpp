#include "wire/scan_files.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>

#include <stb_image_write.h>

#include "drivers/ouster/xyz_lut.hpp"

namespace ballast::wire {
namespace {

namespace ouster = drivers::ouster;

template <class T>
void put(std::vector<char>& out, T value) {
  const std::size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &value, sizeof(T));
}

/// Turbo colour map, polynomial fit (A. Mikhailov, "Turbo, An Improved Rainbow Colormap", Google AI blog
/// 2019; polynomial by R. Du). x in [0, 1].
std::array<std::uint8_t, 3> turbo(double x) {
  x = std::clamp(x, 0.0, 1.0);
  const double r =
      0.13572138 + x * (4.61539260 + x * (-42.66032258 + x * (132.13108234 + x * (-152.94239396 + x * 59.28637943))));
  const double g =
      0.09140261 + x * (2.19418839 + x * (4.84296658 + x * (-14.18503333 + x * (4.27729857 + x * 2.82956604))));
  const double b =
      0.10667330 + x * (12.64194608 + x * (-60.58204836 + x * (110.36276771 + x * (-89.90310912 + x * 27.34824973))));
  auto byte = [](double v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0, 1.0) * 255.0)); };
  return {byte(r), byte(g), byte(b)};
}

/// Value at quantile q of the non-zero entries (0 when there are none).
template <class T>
double quantile_nonzero(const std::vector<T>& values, double q) {
  std::vector<T> v;
  v.reserve(values.size());
  for (const T x : values) {
    if (x != 0) v.push_back(x);
  }
  if (v.empty()) return 0.0;
  const auto k = static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return static_cast<double>(v[k]);
}

/// Destaggers `channel` and paints it: colour(value) for each pixel, rows repeated rows_per_beam times.
template <class T, class Colour>
RgbImage paint(const std::vector<T>& channel, const LidarScan& scan, const ouster::SensorInfo& info, Colour colour) {
  std::vector<T> flat(channel.size());
  ouster::destagger(channel.data(), flat.data(), scan.rings, scan.columns, info.pixel_shift_by_row);
  const int repeat = rows_per_beam(info);
  RgbImage image;
  image.width = scan.columns;
  image.height = scan.rings * repeat;
  image.rgb.assign(static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3, 0);
  for (std::size_t ring = 0; ring < scan.rings; ++ring) {
    for (std::size_t c = 0; c < scan.columns; ++c) {
      const std::array<std::uint8_t, 3> rgb = colour(flat[ring * scan.columns + c]);
      for (int k = 0; k < repeat; ++k) {
        const std::size_t row = ring * static_cast<std::size_t>(repeat) + static_cast<std::size_t>(k);
        std::copy(rgb.begin(), rgb.end(),
                  image.rgb.begin() + static_cast<std::ptrdiff_t>((row * scan.columns + c) * 3));
      }
    }
  }
  return image;
}

}  // namespace

Status write_frame_ply(const LidarScan& scan, const std::filesystem::path& file, std::size_t* vertices) {
  std::size_t n = 0;
  for (const std::uint32_t r : scan.range_mm) n += r != 0 ? 1U : 0U;
  std::vector<char> body;
  body.reserve(n * 26);
  for (std::size_t ring = 0; ring < scan.rings; ++ring) {
    for (std::size_t c = 0; c < scan.columns; ++c) {
      const std::size_t i = scan.index(ring, c);
      if (scan.range_mm[i] == 0) continue;
      const Eigen::Vector3f& p = scan.points_sensor[i];
      put(body, p.x());
      put(body, p.y());
      put(body, p.z());
      put(body, scan.range_mm[i]);
      put(body, scan.reflectivity[i]);
      put(body, scan.signal[i]);
      put(body, scan.near_ir[i]);
      put(body, static_cast<std::uint16_t>(ring));
      put(body, static_cast<std::uint16_t>(c));
    }
  }
  std::ofstream out(file, std::ios::binary);
  if (!out) return Error{file.string() + ": cannot create"};
  out << "ply\nformat binary_little_endian 1.0\n"
      << "comment Ouster frame " << scan.frame_id << ", sensor frame (m), written by ballast-wire\n"
      << "element vertex " << n << "\n"
      << "property float x\nproperty float y\nproperty float z\nproperty uint range_mm\n"
      << "property ushort reflectivity\nproperty ushort signal\nproperty ushort near_ir\n"
      << "property ushort ring\nproperty ushort column\nend_header\n";
  out.write(body.data(), static_cast<std::streamsize>(body.size()));
  if (!out) return Error{file.string() + ": write error"};
  if (vertices != nullptr) *vertices = n;
  return {};
}

int rows_per_beam(const ouster::SensorInfo& info) {
  if (info.beams < 2 || info.columns_per_frame == 0 || info.beam_altitude_deg.size() < 2) return 1;
  const auto [lo, hi] = std::minmax_element(info.beam_altitude_deg.begin(), info.beam_altitude_deg.end());
  const double beam_spacing_deg = (*hi - *lo) / (info.beams - 1);
  const double column_spacing_deg = 360.0 / info.columns_per_frame;
  return std::clamp(static_cast<int>(std::lround(beam_spacing_deg / column_spacing_deg)), 1, 16);
}

RgbImage range_image(const LidarScan& scan, const ouster::SensorInfo& info) {
  // Logarithmic: a street or a tank spans 1–100 m, and a linear map would paint everything near one colour.
  const double near_mm = std::max(quantile_nonzero(scan.range_mm, 0.01), 1.0);
  const double far_mm = std::max(quantile_nonzero(scan.range_mm, 0.99), near_mm * 1.01);
  const double span = std::log(far_mm / near_mm);
  return paint(scan.range_mm, scan, info, [&](std::uint32_t r) -> std::array<std::uint8_t, 3> {
    if (r == 0) return {0, 0, 0};
    return turbo(1.0 - std::log(std::max(static_cast<double>(r), near_mm) / near_mm) / span);
  });
}

RgbImage near_ir_image(const LidarScan& scan, const ouster::SensorInfo& info) {
  // Beam uniformity: each beam's detector has its own gain, which shows as horizontal stripes. Scale every
  // ring to the frame's median (a simple form of the Ouster SDK's BeamUniformityCorrector).
  const double global = quantile_nonzero(scan.near_ir, 0.5);
  std::vector<double> gain(scan.rings, 1.0);
  std::vector<std::uint16_t> row(scan.columns);
  for (std::size_t ring = 0; ring < scan.rings; ++ring) {
    std::copy_n(scan.near_ir.begin() + static_cast<std::ptrdiff_t>(ring * scan.columns), scan.columns, row.begin());
    const double median = quantile_nonzero(row, 0.5);
    if (median > 0.0 && global > 0.0) gain[ring] = std::clamp(global / median, 0.25, 4.0);
  }
  std::vector<double> corrected(scan.near_ir.size());
  for (std::size_t i = 0; i < corrected.size(); ++i) corrected[i] = scan.near_ir[i] * gain[i / scan.columns];
  const double lo = quantile_nonzero(corrected, 0.01);
  const double hi = std::max(quantile_nonzero(corrected, 0.99), lo + 1.0);
  return paint(corrected, scan, info, [&](double v) -> std::array<std::uint8_t, 3> {
    const double x = std::sqrt(std::clamp((v - lo) / (hi - lo), 0.0, 1.0));
    const auto g = static_cast<std::uint8_t>(std::lround(x * 255.0));
    return {g, g, g};
  });
}

Status write_png(const RgbImage& image, const std::filesystem::path& file) {
  if (image.width <= 0 || image.height <= 0) return Error{file.string() + ": empty image"};
  if (stbi_write_png(file.c_str(), image.width, image.height, 3, image.rgb.data(), image.width * 3) == 0) {
    return Error{file.string() + ": cannot write the PNG"};
  }
  return {};
}

}  // namespace ballast::wire
