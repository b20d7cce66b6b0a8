#pragma once
// Files people open to look at one Ouster frame: a point cloud (PLY, for CloudCompare / MeshLab /
// Open3D) and the range and near-IR channels as pictures (PNG), destaggered so the scene looks as a
// camera would see it.
#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/lidar_scan.hpp"
#include "core/result.hpp"
#include "drivers/ouster/ouster_metadata.hpp"

namespace ballast::wire {

/// Binary little-endian PLY, one vertex per pixel with a return (range > 0; no-returns are left out):
///   float x, y, z (m, Ouster sensor frame) | uint range_mm | ushort reflectivity, signal, near_ir
///   | ushort ring (0 = top beam) | ushort column (the measurement id, as the sensor sent it: staggered)
/// Returns the number of vertices written in `vertices` (optional).
Status write_frame_ply(const LidarScan& scan, const std::filesystem::path& file, std::size_t* vertices = nullptr);

/// An 8-bit RGB picture in memory (row-major, 3 bytes per pixel).
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
};

/// Rows per beam so a pixel spans about the same angle both ways: the mean beam spacing over the column
/// spacing (360° / columns), rounded, at least 1 (4 for a 32-beam OS1 at 1024 columns, 1 for 128 beams).
int rows_per_beam(const drivers::ouster::SensorInfo& info);

/// The range channel, destaggered (pixel_shift_by_row), coloured with Google's Turbo map from near (red)
/// to far (blue) on a logarithmic scale between the 1st and 99th percentile of the frame's ranges; no
/// return is black.
RgbImage range_image(const LidarScan& scan, const drivers::ouster::SensorInfo& info);
/// The near-IR channel (ambient light), destaggered, grey: each beam scaled to the frame's median (beam
/// uniformity), then between the 1st and 99th percentile with a square-root curve (ambient light spans
/// decades). A pixel without ambient signal is black.
RgbImage near_ir_image(const LidarScan& scan, const drivers::ouster::SensorInfo& info);

/// Writes the picture as PNG (stb_image_write, the implementation compiled in sim/render.cpp).
Status write_png(const RgbImage& image, const std::filesystem::path& file);

}  // namespace ballast::wire
