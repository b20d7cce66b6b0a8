#pragma once
// Pictures of a scenario for people: a top-down plan (PNG via stb_image_write, text via
// stb_easy_font) and the world as a coloured binary PLY for MeshLab / CloudCompare.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/result.hpp"
#include "sim/geometry.hpp"
#include "sim/scenario.hpp"

namespace ballast::sim {

/// What a mission adds to the plan: the flown path by mode, markers (manholes found), each compartment
/// shaded by its inspection coverage, and their legend. World coordinates (m, ENU).
struct PlanOverlay {
  struct Polyline {
    std::vector<Eigen::Vector2d> points_m;
    std::array<std::uint8_t, 3> colour{0, 0, 0};
    double thickness_px = 3.0;
  };
  struct Marker {
    Eigen::Vector2d position_m = Eigen::Vector2d::Zero();
    std::string text;
    std::array<std::uint8_t, 3> colour{0, 0, 0};
  };
  struct Shade {
    std::string compartment_id;
    double fraction = 0.0;  ///< [0, 1]: 0 red … 1 green
    std::string text;       ///< under the compartment's name, e.g. "98.7 %"
  };
  struct LegendEntry {
    std::array<std::uint8_t, 3> colour{0, 0, 0};
    std::string text;
  };
  std::string title;     ///< replaces the scenario title when not empty
  std::string subtitle;  ///< replaces the second line when not empty
  std::vector<Shade> shades;
  std::vector<Polyline> polylines;
  std::vector<Marker> markers;
  std::string legend_title;
  std::vector<LegendEntry> legend;
};

struct PlanOptions {
  double pixels_per_m = 0;               ///< 0 = automatic (about 1400 px for the plan's longer side)
  const PlanOverlay* overlay = nullptr;  ///< optional mission overlay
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
