#include "sim/render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_easy_font.h>
#include <stb_image_write.h>

namespace ballast::sim {
namespace {

using Rgb = std::array<std::uint8_t, 3>;

constexpr Rgb kWhite = {255, 255, 255};
constexpr Rgb kBlack = {0, 0, 0};
constexpr Rgb kInterior = {226, 234, 244};
constexpr Rgb kManhole = {0, 170, 200};
constexpr Rgb kLarge = {240, 180, 0};
constexpr Rgb kStart = {220, 0, 60};
constexpr Rgb kGrid = {200, 208, 220};

class Canvas {
 public:
  Canvas(int width, int height) : w_(width), h_(height), rgb_(static_cast<std::size_t>(width * height) * 3, 255) {}
  [[nodiscard]] int width() const { return w_; }
  [[nodiscard]] int height() const { return h_; }

  void pixel(int x, int y, const Rgb& c) {
    if (x < 0 || y < 0 || x >= w_ || y >= h_) return;
    const std::size_t i =
        (static_cast<std::size_t>(y) * static_cast<std::size_t>(w_) + static_cast<std::size_t>(x)) * 3;
    rgb_[i] = c[0];
    rgb_[i + 1] = c[1];
    rgb_[i + 2] = c[2];
  }
  /// Fills [x0, x1] × [y0, y1] (pixel coordinates, any order), rounded outward so nothing thin vanishes.
  void fill_rect(double x0, double y0, double x1, double y1, const Rgb& c) {
    const int ix0 = static_cast<int>(std::floor(std::min(x0, x1)));
    const int ix1 = std::max(ix0 + 1, static_cast<int>(std::ceil(std::max(x0, x1))));
    const int iy0 = static_cast<int>(std::floor(std::min(y0, y1)));
    const int iy1 = std::max(iy0 + 1, static_cast<int>(std::ceil(std::max(y0, y1))));
    for (int y = std::max(0, iy0); y < std::min(h_, iy1); ++y)
      for (int x = std::max(0, ix0); x < std::min(w_, ix1); ++x) pixel(x, y, c);
  }
  void outline_rect(double x0, double y0, double x1, double y1, int thickness, const Rgb& c) {
    const double t = thickness;
    fill_rect(x0, y0, x1, y0 + t, c);
    fill_rect(x0, y1 - t, x1, y1, c);
    fill_rect(x0, y0, x0 + t, y1, c);
    fill_rect(x1 - t, y0, x1, y1, c);
  }
  void fill_triangle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, const Rgb& colour) {
    const Eigen::Vector2d lo = a.cwiseMin(b).cwiseMin(c);
    const Eigen::Vector2d hi = a.cwiseMax(b).cwiseMax(c);
    auto edge = [](const Eigen::Vector2d& p, const Eigen::Vector2d& q, const Eigen::Vector2d& r) {
      return (q.x() - p.x()) * (r.y() - p.y()) - (q.y() - p.y()) * (r.x() - p.x());
    };
    const double area = edge(a, b, c);
    if (std::abs(area) < 1e-12) return;
    for (int y = std::max(0, static_cast<int>(lo.y())); y <= std::min(h_ - 1, static_cast<int>(hi.y())); ++y) {
      for (int x = std::max(0, static_cast<int>(lo.x())); x <= std::min(w_ - 1, static_cast<int>(hi.x())); ++x) {
        const Eigen::Vector2d p(x + 0.5, y + 0.5);
        const double e0 = edge(a, b, p) / area;
        const double e1 = edge(b, c, p) / area;
        const double e2 = edge(c, a, p) / area;
        if (e0 >= 0 && e1 >= 0 && e2 >= 0) pixel(x, y, colour);
      }
    }
  }
  void line(Eigen::Vector2d a, Eigen::Vector2d b, double thickness, const Rgb& c) {
    const double length = (b - a).norm();
    const int steps = std::max(1, static_cast<int>(length * 2));
    for (int i = 0; i <= steps; ++i) {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(i) / steps);
      fill_rect(p.x() - 0.5 * thickness, p.y() - 0.5 * thickness, p.x() + 0.5 * thickness, p.y() + 0.5 * thickness, c);
    }
  }
  /// Text with its top-left corner at (x, y); `scale` pixels per font unit.
  void text(double x, double y, const std::string& s, int scale, const Rgb& c) {
    std::vector<char> buffer(s.size() * 300 + 64);
    std::string copy = s;
    const int quads = stb_easy_font_print(0, 0, copy.data(), nullptr, buffer.data(), static_cast<int>(buffer.size()));
    for (int q = 0; q < quads; ++q) {
      const auto* v = reinterpret_cast<const float*>(buffer.data() + static_cast<std::size_t>(q) * 64);
      // Four vertices of 16 bytes: (x, y, z, rgba); the quad is axis-aligned.
      const double qx0 = std::min({v[0], v[4], v[8], v[12]});
      const double qx1 = std::max({v[0], v[4], v[8], v[12]});
      const double qy0 = std::min({v[1], v[5], v[9], v[13]});
      const double qy1 = std::max({v[1], v[5], v[9], v[13]});
      const int ix0 = static_cast<int>(std::lround(x + qx0 * scale));
      const int ix1 = static_cast<int>(std::lround(x + qx1 * scale));
      const int iy0 = static_cast<int>(std::lround(y + qy0 * scale));
      const int iy1 = static_cast<int>(std::lround(y + qy1 * scale));
      for (int py = iy0; py < iy1; ++py)
        for (int px = ix0; px < ix1; ++px) pixel(px, py, c);
    }
  }
  static int text_width(const std::string& s, int scale) {
    std::string copy = s;
    return stb_easy_font_width(copy.data()) * scale;
  }
  static int text_height(int scale) { return 7 * scale; }
  /// Text on a white box, centred at (cx, cy).
  void label(double cx, double cy, const std::string& s, int scale, const Rgb& c) {
    const double tw = text_width(s, scale);
    const double th = text_height(scale);
    fill_rect(cx - 0.5 * tw - 3, cy - 0.5 * th - 3, cx + 0.5 * tw + 3, cy + 0.5 * th + 2, kWhite);
    text(cx - 0.5 * tw, cy - 0.5 * th, s, scale, c);
  }
  Status write_png(const std::filesystem::path& file) const {
    if (stbi_write_png(file.string().c_str(), w_, h_, 3, rgb_.data(), w_ * 3) == 0) {
      return Error{file.string() + ": cannot write PNG"};
    }
    return {};
  }

 private:
  int w_, h_;
  std::vector<std::uint8_t> rgb_;
};

std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  std::string s = buf;
  // 4.00 -> 4, 3.50 -> 3.5: sizes read better without trailing zeros.
  if (s.find('.') != std::string::npos) {
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
  }
  return s;
}

std::string size_text(const Eigen::Vector3d& size) {
  return fixed(size.x(), 2) + " x " + fixed(size.y(), 2) + " x " + fixed(size.z(), 2) + " m";
}

}  // namespace

std::array<std::uint8_t, 3> label_colour(Label label) {
  switch (label) {
    case Label::kPlate:
      return {60, 60, 68};
    case Label::kLongitudinal:
      return {31, 119, 180};
    case Label::kWebFrame:
      return {255, 127, 14};
    case Label::kBracket:
      return {148, 103, 189};
    case Label::kStiffener:
      return {44, 160, 44};
    case Label::kAnode:
      return {214, 39, 40};
  }
  return {0, 0, 0};
}

Status write_plan_png(const Scenario& scenario, const WorldGeometry& geometry, const std::filesystem::path& file,
                      const PlanOptions& options) {
  const Aabb world = geometry.bounds();
  // Auto scale: about 1400 px for the longer side of the plan.
  const double ppm = options.pixels_per_m > 0
                         ? options.pixels_per_m
                         : std::clamp(1400.0 / std::max(world.size().x(), world.size().y()), 20.0, 150.0);
  const int margin_left = 60;
  const int margin_top = 100;
  const int gap = 90;  // between the plan and the elevation
  // Wide enough for the longest legend line (the mission's overlay adds its own).
  int legend_width = 460;
  const auto widen = [&legend_width](const std::string& text, int indent_px) {
    legend_width = std::max(legend_width, indent_px + Canvas::text_width(text, 2) + 20);
  };
  widen("openings (width x height, sill above floor):", 0);
  if (options.overlay != nullptr) {
    for (const auto& e : options.overlay->legend) widen(e.text, 38);
  }
  const int map_w = static_cast<int>(std::ceil(world.size().x() * ppm));
  const int map_h = static_cast<int>(std::ceil(world.size().y() * ppm));
  const int elev_h = static_cast<int>(std::ceil(world.size().z() * ppm));
  const int elev_top = margin_top + map_h + gap;
  int width = margin_left + map_w + 50 + legend_width;
  // ... and for the title lines (a small tank's plan is narrower than a mission's title).
  const std::string default_subtitle =
      "plan from above, cut at mid-height (ceiling and upper structure removed); delta_max " +
      fixed(scenario.mission.delta_max_m, 2) + " m, seed " + std::to_string(scenario.seed);
  const std::string& subtitle =
      options.overlay != nullptr && !options.overlay->subtitle.empty() ? options.overlay->subtitle : default_subtitle;
  width = std::max(width, margin_left + Canvas::text_width(subtitle, 2) + 20);
  if (options.overlay != nullptr)
    width = std::max(width, margin_left + Canvas::text_width(options.overlay->title, 4) + 20);
  const int legend_extra = options.overlay != nullptr ? 120 + 28 * static_cast<int>(options.overlay->legend.size()) : 0;
  const int height = std::max(elev_top + elev_h + 120, margin_top + 700 + legend_extra);
  if (static_cast<double>(width) * height > 1.0e8) return Error{file.string() + ": the picture would be too large"};
  Canvas canvas(width, height);
  auto to_px = [&](double x, double y) {
    return Eigen::Vector2d(margin_left + (x - world.min.x()) * ppm, margin_top + (world.max.y() - y) * ppm);
  };
  auto rect = [&](double x0, double y0, double x1, double y1, const Rgb& c) {
    const Eigen::Vector2d a = to_px(x0, y0);
    const Eigen::Vector2d b = to_px(x1, y1);
    canvas.fill_rect(a.x(), a.y(), b.x(), b.y(), c);
  };
  // Elevation: x to the right, z up, looking north.
  auto to_elev = [&](double x, double z) {
    return Eigen::Vector2d(margin_left + (x - world.min.x()) * ppm, elev_top + (world.max.z() - z) * ppm);
  };
  auto erect = [&](double x0, double z0, double x1, double z1, const Rgb& c) {
    const Eigen::Vector2d a = to_elev(x0, z0);
    const Eigen::Vector2d b = to_elev(x1, z1);
    canvas.fill_rect(a.x(), a.y(), b.x(), b.y(), c);
  };

  // ---- plan ----
  for (double x = std::ceil(world.min.x()); x <= world.max.x(); x += 1.0) {
    rect(x, world.min.y(), x + 0.5 / ppm, world.max.y(), kGrid);
  }
  for (double y = std::ceil(world.min.y()); y <= world.max.y(); y += 1.0) {
    rect(world.min.x(), y, world.max.x(), y + 0.5 / ppm, kGrid);
  }
  const PlanOverlay* overlay = options.overlay;
  auto shade_of = [&](const std::string& id) -> const PlanOverlay::Shade* {
    if (overlay == nullptr) return nullptr;
    for (const auto& sh : overlay->shades) {
      if (sh.compartment_id == id) return &sh;
    }
    return nullptr;
  };
  for (const Compartment& c : scenario.compartments) {
    Rgb colour = kInterior;
    if (const PlanOverlay::Shade* sh = shade_of(c.id)) {
      // Light red (nothing seen) … light green (everything seen).
      const double f = std::clamp(sh->fraction, 0.0, 1.0);
      colour = {static_cast<std::uint8_t>(250 - 60 * f), static_cast<std::uint8_t>(200 + 45 * f),
                static_cast<std::uint8_t>(200 - 10 * f)};
    }
    rect(c.interior.min.x(), c.interior.min.y(), c.interior.max.x(), c.interior.max.y(), colour);
  }
  // Structure in the lower half of each compartment and the walls, lowest first (a cut-away plan).
  std::vector<std::uint32_t> order;
  const auto& pieces = geometry.pieces();
  for (std::uint32_t i = 0; i < pieces.size(); ++i) {
    const Piece& p = pieces[i];
    if (p.label == Label::kPlate) {
      if (p.kind != PieceKind::kTriangle && p.bounds.size().z() < 0.3) continue;  // floors, ceilings, fillets
    } else if (auto c = scenario.compartment_at(p.bounds.centre(), 0.1)) {
      const Aabb& in = scenario.compartments[*c].interior;
      if (p.bounds.min.z() > in.min.z() + 0.5 * in.size().z()) continue;
    }
    order.push_back(i);
  }
  std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return pieces[a].bounds.max.z() < pieces[b].bounds.max.z();
  });
  const auto& vertices = geometry.vertices();
  for (std::uint32_t i : order) {
    const Piece& p = pieces[i];
    const Rgb colour = label_colour(p.label);
    if (p.kind == PieceKind::kTriangle) {
      const Eigen::Vector3d& a = vertices[p.first_vertex];
      const Eigen::Vector3d& b = vertices[p.first_vertex + 1];
      const Eigen::Vector3d& c = vertices[p.first_vertex + 2];
      canvas.fill_triangle(to_px(a.x(), a.y()), to_px(b.x(), b.y()), to_px(c.x(), c.y()), colour);
    } else {
      rect(p.bounds.min.x(), p.bounds.min.y(), p.bounds.max.x(), p.bounds.max.y(), colour);
    }
  }
  // Openings: a bar across the wall as wide as the opening, tagged M1.. (manholes) / O1.. (large).
  const bool tag_openings = scenario.openings.size() <= 12;
  int manholes = 0;
  int large = 0;
  std::vector<std::string> tags;
  for (const Opening& o : scenario.openings) {
    const bool manhole = o.kind == OpeningKind::kManhole;
    tags.push_back(manhole ? "M" + std::to_string(++manholes) : "O" + std::to_string(++large));
    const Aabb hole = o.hole_box();
    const double pad = 6.0 / ppm;
    Aabb bar = hole;
    bar.min[o.axis] -= pad;
    bar.max[o.axis] += pad;
    rect(bar.min.x(), bar.min.y(), bar.max.x(), bar.max.y(), manhole ? kManhole : kLarge);
    if (tag_openings) {
      const Eigen::Vector2d p =
          to_px(o.axis == 0 ? o.centre_m.x() : hole.max.x() + 0.25, o.axis == 0 ? hole.min.y() - 0.25 : o.centre_m.y());
      canvas.label(p.x(), p.y(), tags.back(), 2, kBlack);
    }
  }
  // The mission's path and markers, above the structure.
  if (overlay != nullptr) {
    for (const auto& line : overlay->polylines) {
      for (std::size_t i = 1; i < line.points_m.size(); ++i) {
        canvas.line(to_px(line.points_m[i - 1].x(), line.points_m[i - 1].y()),
                    to_px(line.points_m[i].x(), line.points_m[i].y()), line.thickness_px, line.colour);
      }
    }
    for (const auto& m : overlay->markers) {
      const Eigen::Vector2d p = to_px(m.position_m.x(), m.position_m.y());
      canvas.fill_rect(p.x() - 7, p.y() - 7, p.x() + 7, p.y() + 7, m.colour);
      canvas.outline_rect(p.x() - 8, p.y() - 8, p.x() + 8, p.y() + 8, 2, kBlack);
      if (!m.text.empty()) {
        canvas.fill_rect(p.x() + 10, p.y() - 10, p.x() + 14 + Canvas::text_width(m.text, 2), p.y() + 8, kWhite);
        canvas.text(p.x() + 12, p.y() - 8, m.text, 2, kBlack);
      }
    }
  }
  // Compartment names and sizes (and the mission's coverage) in the upper-left corner of each.
  for (const Compartment& c : scenario.compartments) {
    const Eigen::Vector2d p = to_px(c.interior.min.x(), c.interior.max.y());
    const std::string size = size_text(c.interior.size());
    const PlanOverlay::Shade* sh = shade_of(c.id);
    const std::string extra = sh != nullptr ? sh->text : std::string();
    const int w = std::max(Canvas::text_width(size, 2), Canvas::text_width(extra, 2));
    canvas.fill_rect(p.x() + 8, p.y() + 14, p.x() + 16 + w, p.y() + (extra.empty() ? 64 : 88), kWhite);
    canvas.text(p.x() + 12, p.y() + 17, c.id, 3, kBlack);
    canvas.text(p.x() + 12, p.y() + 44, size, 2, kBlack);
    if (!extra.empty()) canvas.text(p.x() + 12, p.y() + 66, extra, 2, kBlack);
  }
  // The start pose: the robot's footprint and its heading, on top of everything.
  {
    const Eigen::Vector3d& s = scenario.mission.start_position_m;
    const double hx = 0.5 * scenario.vehicle.box_size_m.x();
    const double hy = 0.5 * scenario.vehicle.box_size_m.y();
    const Eigen::Vector2d a = to_px(s.x() - hx, s.y() + hy);
    const Eigen::Vector2d b = to_px(s.x() + hx, s.y() - hy);
    canvas.outline_rect(a.x(), a.y(), b.x(), b.y(), 3, kStart);
    const double yaw = scenario.mission.start_yaw_rad;
    canvas.line(to_px(s.x(), s.y()), to_px(s.x() + 0.7 * std::cos(yaw), s.y() + 0.7 * std::sin(yaw)), 3, kStart);
    canvas.fill_rect(a.x(), b.y() + 4, a.x() + Canvas::text_width("start", 2) + 6, b.y() + 22, kWhite);
    canvas.text(a.x() + 3, b.y() + 6, "start", 2, kStart);
  }

  // ---- elevation (looking north): the front row's interiors, walls with their openings, the height cap ----
  // A grid's rows stand behind one another in this view: only the front one is drawn (a compartment with none in
  // front of it over the same x), with the openings of its compartments, each tagged as in the plan — drawn on top
  // of each other, two rows' openings in the same x-wall would read as one.
  std::vector<std::uint8_t> front(scenario.compartments.size(), 1);
  for (std::size_t i = 0; i < scenario.compartments.size(); ++i) {
    const Aabb& a = scenario.compartments[i].interior;
    for (const Compartment& other : scenario.compartments) {
      const Aabb& b = other.interior;
      const bool over_same_x = std::min(a.max.x(), b.max.x()) - std::max(a.min.x(), b.min.x()) > 1e-6;
      if (over_same_x && b.max.y() <= a.min.y() + 1e-6) front[i] = 0;
    }
  }
  std::vector<const Compartment*> drawn;
  for (std::size_t i = 0; i < scenario.compartments.size(); ++i) {
    if (front[i] != 0) drawn.push_back(&scenario.compartments[i]);
  }
  const bool rows_behind = drawn.size() < scenario.compartments.size();
  canvas.text(margin_left, elev_top - 40,
              rows_behind ? "elevation of the front (south) row, looking north (x right, z up)"
                          : "elevation, looking north (x right, z up)",
              2, kBlack);
  for (const Compartment* front_one : drawn) {
    const Compartment& c = *front_one;
    const double t = c.plate_thickness_m;
    erect(c.interior.min.x() - t, c.interior.min.z() - t, c.interior.max.x() + t, c.interior.max.z() + t,
          label_colour(Label::kPlate));
  }
  for (const Compartment* front_one : drawn) {
    const Compartment& c = *front_one;
    erect(c.interior.min.x(), c.interior.min.z(), c.interior.max.x(), c.interior.max.z(), kInterior);
  }
  for (const Compartment* front_one : drawn) {
    const Compartment& c = *front_one;
    // Walls as 3 px outlines so the thin plates stay visible at any scale.
    const Eigen::Vector2d a = to_elev(c.interior.min.x(), c.interior.max.z());
    const Eigen::Vector2d b = to_elev(c.interior.max.x(), c.interior.min.z());
    canvas.outline_rect(a.x() - 2, a.y() - 2, b.x() + 2, b.y() + 2, 3, label_colour(Label::kPlate));
  }
  for (std::size_t k = 0; k < scenario.openings.size(); ++k) {
    const Opening& o = scenario.openings[k];
    if (front[o.a] == 0 && front[o.b] == 0) continue;
    const Aabb h = o.hole_box();
    const Rgb colour = o.kind == OpeningKind::kManhole ? kManhole : kLarge;
    if (o.axis == 0) {
      // Seen edge-on: a gap in the wall line from the sill to the top of the opening.
      erect(h.min.x() - 4.0 / ppm, h.min.z(), h.max.x() + 4.0 / ppm, h.max.z(), colour);
    } else {
      // Seen face-on: the opening's outline in the wall behind.
      const Eigen::Vector2d a = to_elev(h.min.x(), h.max.z());
      const Eigen::Vector2d b = to_elev(h.max.x(), h.min.z());
      canvas.outline_rect(a.x(), a.y(), b.x(), b.y(), 2, colour);
    }
    if (tag_openings) {
      const Eigen::Vector2d p = to_elev(o.axis == 0 ? h.max.x() + 0.1 : h.max.x() + 0.05, h.max.z());
      canvas.label(p.x() + 4, p.y(), tags[k], 2, kBlack);
    }
  }
  for (const Compartment* front_one : drawn) {
    const Compartment& c = *front_one;
    const Eigen::Vector2d p = to_elev(c.interior.min.x(), c.interior.max.z());
    canvas.text(p.x() + 8, p.y() + 8, c.id, 2, kBlack);
  }
  const double cap = scenario.mission.max_flight_height_m;
  double top = world.min.z();
  for (const Compartment& c : scenario.compartments) top = std::max(top, c.interior.max.z());
  if (cap < top - 0.5 * scenario.vehicle.box_size_m.z()) {
    for (double x = world.min.x(); x < world.max.x(); x += 0.3) {
      erect(x, cap - 1.0 / ppm, std::min(x + 0.15, world.max.x()), cap + 1.0 / ppm, kStart);
    }
    const Eigen::Vector2d p = to_elev(world.max.x(), cap);
    canvas.text(p.x() + 8, p.y() - 6, "height cap " + fixed(cap, 2) + " m", 2, kStart);
  }
  if (const auto start = scenario.compartment_at(scenario.mission.start_position_m); start && front[*start] != 0) {
    // The start box, when it is in the row drawn (a start behind it would look as if it were in front).
    const Eigen::Vector3d& s = scenario.mission.start_position_m;
    const Eigen::Vector2d a =
        to_elev(s.x() - 0.5 * scenario.vehicle.box_size_m.x(), s.z() + 0.5 * scenario.vehicle.box_size_m.z());
    const Eigen::Vector2d b =
        to_elev(s.x() + 0.5 * scenario.vehicle.box_size_m.x(), s.z() - 0.5 * scenario.vehicle.box_size_m.z());
    canvas.outline_rect(a.x(), a.y(), b.x(), b.y(), 2, kStart);
  }

  // ---- title ----
  std::string title = scenario.name + ": " + std::to_string(scenario.compartments.size()) + " compartments";
  if (manholes > 0) title += ", " + std::to_string(manholes) + " manholes";
  if (large > 0) title += ", " + std::to_string(large) + " large openings";
  if (overlay != nullptr && !overlay->title.empty()) title = overlay->title;
  canvas.text(margin_left, 18, title, 4, kBlack);
  canvas.text(margin_left, 58, subtitle, 2, kBlack);

  // ---- legend ----
  int lx = margin_left + map_w + 50;
  int ly = margin_top;
  canvas.text(lx, ly, "legend", 3, kBlack);
  ly += 34;
  auto swatch = [&](const Rgb& c, const std::string& text) {
    canvas.fill_rect(lx, ly, lx + 28, ly + 16, c);
    canvas.text(lx + 38, ly + 1, text, 2, kBlack);
    ly += 28;
  };
  swatch(kInterior, "compartment free space");
  for (std::size_t l = 0; l < kLabelCount; ++l) {
    const auto label = static_cast<Label>(l);
    swatch(label_colour(label), label == Label::kPlate ? "plate (walls)" : label_name(label));
  }
  swatch(kManhole, "manhole (a hole in the wall)");
  swatch(kLarge, "large opening");
  canvas.outline_rect(lx, ly, lx + 28, ly + 16, 3, kStart);
  canvas.text(lx + 38, ly + 1, "robot at the start (0.38 x 0.38 m)", 2, kBlack);
  ly += 40;
  canvas.text(lx, ly, "openings (width x height, sill above floor):", 2, kBlack);
  ly += 24;
  if (tag_openings) {
    for (std::size_t k = 0; k < scenario.openings.size(); ++k) {
      const Opening& o = scenario.openings[k];
      canvas.text(lx, ly,
                  tags[k] + "  " + scenario.compartments[o.a].id + "-" + scenario.compartments[o.b].id + "  " +
                      fixed(o.width_m, 2) + " x " + fixed(o.height_m, 2) + " m, sill " + fixed(o.sill_m, 2) + " m",
                  2, kBlack);
      ly += 22;
    }
  } else {
    std::vector<std::string> kinds;
    for (const Opening& o : scenario.openings) {
      const std::string k = std::string(o.kind == OpeningKind::kManhole ? "manholes " : "large openings ") +
                            fixed(o.width_m, 2) + " x " + fixed(o.height_m, 2) + " m, sill " + fixed(o.sill_m, 2) +
                            " m";
      if (std::find(kinds.begin(), kinds.end(), k) == kinds.end()) kinds.push_back(k);
    }
    for (const std::string& k : kinds) {
      canvas.text(lx, ly, "all " + k, 2, kBlack);
      ly += 22;
    }
  }
  ly += 16;
  canvas.text(lx, ly, "grid lines every 1 m; x east, y north", 2, kBlack);
  if (overlay != nullptr && !overlay->legend.empty()) {
    ly += 40;
    canvas.text(lx, ly, overlay->legend_title.empty() ? "mission" : overlay->legend_title, 3, kBlack);
    ly += 34;
    for (const auto& e : overlay->legend) swatch(e.colour, e.text);
  }

  // ---- scale bar ----
  const double bar_y = height - 60;
  const int bar_m = world.size().x() > 12 ? 5 : 2;
  for (int m = 0; m < bar_m; ++m) {
    canvas.fill_rect(margin_left + m * ppm, bar_y, margin_left + (m + 1) * ppm, bar_y + 10,
                     m % 2 == 0 ? kBlack : kWhite);
  }
  canvas.outline_rect(margin_left, bar_y, margin_left + bar_m * ppm, bar_y + 10, 1, kBlack);
  canvas.text(margin_left, bar_y + 18, "0", 2, kBlack);
  canvas.text(margin_left + bar_m * ppm - 20, bar_y + 18, std::to_string(bar_m) + " m", 2, kBlack);
  return canvas.write_png(file);
}

Status write_world_ply(const WorldGeometry& geometry, const std::filesystem::path& file) {
  std::ofstream out(file, std::ios::binary);
  if (!out) return Error{file.string() + ": cannot open for writing"};
  const auto& vertices = geometry.vertices();
  const auto& triangles = geometry.triangles();
  out << "ply\nformat binary_little_endian 1.0\ncomment Ballast simulator world; label: 0 plate, 1 longitudinal, "
         "2 web_frame, 3 bracket, 4 stiffener, 5 anode\n"
      << "element vertex " << vertices.size() << "\nproperty float x\nproperty float y\nproperty float z\n"
      << "element face " << triangles.size()
      << "\nproperty list uchar int vertex_indices\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
         "property uchar label\nend_header\n";
  for (const auto& v : vertices) {
    const float xyz[3] = {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
    out.write(reinterpret_cast<const char*>(xyz), sizeof(xyz));
  }
  for (std::size_t t = 0; t < triangles.size(); ++t) {
    const std::uint8_t n = 3;
    out.write(reinterpret_cast<const char*>(&n), 1);
    for (std::uint32_t idx : triangles[t]) {
      const auto i = static_cast<std::int32_t>(idx);
      out.write(reinterpret_cast<const char*>(&i), sizeof(i));
    }
    const Label label = geometry.triangle_label(static_cast<std::uint32_t>(t));
    const Rgb c = label_colour(label);
    out.write(reinterpret_cast<const char*>(c.data()), 3);
    const auto l = static_cast<std::uint8_t>(label);
    out.write(reinterpret_cast<const char*>(&l), 1);
  }
  if (!out) return Error{file.string() + ": write failed"};
  return {};
}

}  // namespace ballast::sim
