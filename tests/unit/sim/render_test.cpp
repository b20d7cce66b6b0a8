#include "sim/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sim/geometry.hpp"
#include "sim_test_support.hpp"

#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb_image.h>

namespace ballast::sim {
namespace {

// A 2 × 2 tank: the front (south) row K1 | K2 joined by a manhole, the back row K3 | K4 by a large opening in
// the same x-wall, and K1-K3 by a manhole in the y-wall between the rows.
std::string two_rows_yaml() {
  return "name: rows\nseed: 3\ncompartments:\n  grid: {rows: 2, cols: 2, length_m: 3, width_m: 2.5, height_m: 2.5, "
         "plate_thickness_m: 0.02}\n"
         "openings:\n"
         "  - {between: [K1, K2], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.6, corner_radius_m: 0.1}\n"
         "  - {between: [K3, K4], type: large, width_m: 1.2, height_m: 2.0}\n"
         "  - {between: [K1, K3], type: manhole, width_m: 0.6, height_m: 0.8, sill_m: 0.6, corner_radius_m: 0.1}\n"
         "mission:\n  start_position_m: [1.5, 1.2, 1.0]\n  delta_max_m: 1.25\n" +
         test::quiet_models();
}

constexpr std::uint8_t kStartRgb[3] = {220, 0, 60};  // render.cpp's colour of the start box

struct Picture {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  /// Pixels of colour `c` in rows [row_begin, row_end).
  [[nodiscard]] int count(std::uint8_t r, std::uint8_t g, std::uint8_t b, int row_begin, int row_end) const {
    int n = 0;
    for (int y = std::max(0, row_begin); y < std::min(height, row_end); ++y) {
      for (int x = 0; x < width; ++x) {
        const std::size_t i =
            3 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x));
        n += rgb[i] == r && rgb[i + 1] == g && rgb[i + 2] == b ? 1 : 0;
      }
    }
    return n;
  }
};

Picture read_png(const std::filesystem::path& file) {
  Picture p;
  int channels = 0;
  unsigned char* data = stbi_load(file.string().c_str(), &p.width, &p.height, &channels, 3);
  if (data == nullptr) return p;
  p.rgb.assign(data, data + static_cast<std::size_t>(p.width) * static_cast<std::size_t>(p.height) * 3);
  stbi_image_free(data);
  return p;
}

/// The scenario's plan.png at 60 px/m, read back, with the row where the plan ends and the elevation's band begins.
struct Rendered {
  Picture pic;
  int plan_end = 0;         ///< the plan occupies rows [100, plan_end) (render.cpp's layout)
  int elevation_begin = 0;  ///< below the plan's bottom labels, above the elevation's caption (90 px below)
};

Rendered render(const std::string& yaml) {
  Rendered r;
  const Scenario s = test::parse_or_die(yaml);
  auto world = build_world(s);
  EXPECT_TRUE(world.ok()) << (world.ok() ? "" : world.error().message);
  if (!world.ok()) return r;
  const ballast::test::TempDir dir("ballast-plan-png");
  const auto file = dir.path() / "plan.png";
  constexpr double kPpm = 60.0;
  EXPECT_TRUE(write_plan_png(s, *world, file, {kPpm}).ok());
  r.pic = read_png(file);
  EXPECT_GT(r.pic.width, 0) << "not a readable PNG";
  r.plan_end = 100 + static_cast<int>(std::ceil(world->bounds().size().y() * kPpm));
  r.elevation_begin = r.plan_end + 60;
  return r;
}

TEST(PlanPicture, TheElevationShowsTheFrontRowAndItsOpeningsNotTheRowBehind) {
  const Rendered r = render(two_rows_yaml());
  // The large opening (K3-K4, back row) is in the plan, not in the elevation; the manholes are in both.
  EXPECT_GT(r.pic.count(240, 180, 0, 100, r.plan_end), 100) << "the large opening's bar in the plan";
  EXPECT_EQ(r.pic.count(240, 180, 0, r.elevation_begin, r.pic.height), 0) << "the back row's opening drawn in front";
  EXPECT_GT(r.pic.count(0, 170, 200, r.elevation_begin, r.pic.height), 50) << "the front row's manholes (K1-K2, K1-K3)";
}

TEST(PlanPicture, TheStartBoxIsInTheElevationOnlyWhenTheStartIsInTheFrontRow) {
  for (const bool in_front : {true, false}) {
    std::string text = two_rows_yaml();
    if (!in_front) text.replace(text.find("[1.5, 1.2, 1.0]"), 15, "[1.5, 3.7, 1.0]");  // in K3, behind K1
    const Rendered r = render(text);
    const auto start_pixels = [&r](int begin, int end) {
      return r.pic.count(kStartRgb[0], kStartRgb[1], kStartRgb[2], begin, end);
    };
    EXPECT_GT(start_pixels(100, r.plan_end), 20) << "the start in the plan";
    if (in_front) {
      EXPECT_GT(start_pixels(r.elevation_begin, r.pic.height), 20) << "a start in K1 is drawn in K1's elevation";
    } else {
      EXPECT_EQ(start_pixels(r.elevation_begin, r.pic.height), 0) << "a start in K3 (behind) is not drawn as if in K1";
    }
  }
}

}  // namespace
}  // namespace ballast::sim
