#pragma once
// Pictures of a scenario for people: a top-down plan (PNG via stb_image_write, text via
// stb_easy_font) and the world as a coloured binary PLY for MeshLab / CloudCompare.
#include <filesystem>

#include "core/result.hpp"
#include "sim/geometry.hpp"
#include "sim/scenario.hpp"

namespace ballast::sim {

struct PlanOptions {
  double pixels_per_m = 0;  ///< 0 = automatic (about 1400 px for the plan's longer side)
};

/// The plan view cut at mid-height: compartments (id and size), walls, openings (marked and, when
/// few, labelled with their size), structure coloured by label, the start pose, a legend, a scale
/// bar and the axes.
Status write_plan_png(const Scenario& scenario, const WorldGeometry& geometry, const std::filesystem::path& file,
                      const PlanOptions& options = {});

/// Every triangle with a per-face colour (by label) and a `label` property (the Label value).
Status write_world_ply(const WorldGeometry& geometry, const std::filesystem::path& file);

/// RGB of a label in the pictures.
std::array<std::uint8_t, 3> label_colour(Label label);

}  // namespace ballast::sim
