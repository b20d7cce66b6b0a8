#include "sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include "config/config.hpp"
#include "sim/rng.hpp"

namespace ballast::sim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kMinWallGapM = 0.001;  // neighbours closer than this have no wall between them

const std::array<const char*, kLabelCount> kLabelNames = {"plate",   "longitudinal", "web_frame",
                                                          "bracket", "stiffener",    "anode"};

// The source tree, found from this file's own path (CMake compiles with absolute paths), so the
// built-ins are found from any working directory without installing them.
std::filesystem::path source_root() {
  return std::filesystem::path(__FILE__).parent_path().parent_path().parent_path();
}

std::filesystem::path default_lidar_metadata() {
  if (const char* dir = std::getenv("BALLAST_SHARED_DATA_DIR"); dir != nullptr && *dir != '\0') {
    return std::filesystem::path(dir) / "ouster" / "rmf_os0_64.json";
  }
  return (source_root().parent_path() / "shared" / "data" / "ouster" / "rmf_os0_64.json").lexically_normal();
}

std::filesystem::path resolve_relative(const std::filesystem::path& base_dir, const std::string& file) {
  std::filesystem::path p(file);
  if (p.is_relative() && !base_dir.empty()) p = base_dir / p;
  return p.lexically_normal();
}

struct Loader {
  config::Reader& r;
  std::filesystem::path base_dir;
  Scenario s;

  static constexpr config::Range kPositive{1e-3, 1e4};
  static constexpr config::Range kNonNegative{0.0, 1e4};

  void read_grid(config::Section grid) {
    const Eigen::Vector3d origin = grid.optional_vec3("origin_m", Eigen::Vector3d::Zero(), {-1e4, 1e4});
    const int rows = grid.required<int>("rows", {1, 100});
    const int cols = grid.required<int>("cols", {1, 100});
    const double thickness = grid.optional<double>("plate_thickness_m", 0.02, {0.001, 0.5});
    const double height = grid.required<double>("height_m", kPositive);
    const std::string prefix = grid.optional<std::string>("id_prefix", "K");
    auto sizes = [&](const char* list_key, const char* single_key, int count) {
      std::vector<double> out;
      if (grid.has(list_key)) {
        out = grid.required<std::vector<double>>(list_key, kPositive);
        if (grid.has(single_key)) grid.fail(single_key, std::string("give either ") + list_key + " or " + single_key);
        grid.optional<double>(single_key, 0.0);
        if (!out.empty() && static_cast<int>(out.size()) != count) {
          grid.fail(list_key, "expected " + std::to_string(count) + " sizes, got " + std::to_string(out.size()));
          out.clear();
        }
      } else {
        grid.optional<std::vector<double>>(list_key, {});
        const double v = grid.required<double>(single_key, kPositive);
        out.assign(static_cast<std::size_t>(std::max(count, 0)), v);
      }
      return out;
    };
    const std::vector<double> lengths = sizes("col_lengths_m", "length_m", cols);
    const std::vector<double> widths = sizes("row_widths_m", "width_m", rows);
    if (lengths.size() != static_cast<std::size_t>(cols) || widths.size() != static_cast<std::size_t>(rows)) return;
    double y = origin.y();
    for (int row = 0; row < rows; ++row) {
      double x = origin.x();
      for (int col = 0; col < cols; ++col) {
        Compartment c;
        c.id = prefix + std::to_string(row * cols + col + 1);
        c.interior.min = {x, y, origin.z()};
        c.interior.max = {x + lengths[static_cast<std::size_t>(col)], y + widths[static_cast<std::size_t>(row)],
                          origin.z() + height};
        c.plate_thickness_m = thickness;
        s.compartments.push_back(c);
        x += lengths[static_cast<std::size_t>(col)] + thickness;
      }
      y += widths[static_cast<std::size_t>(row)] + thickness;
    }
  }

  void read_list(config::Section& parent, double default_thickness) {
    for (config::Section item : parent.sequence("list")) {
      Compartment c;
      c.id = item.required<std::string>("id");
      const Eigen::Vector3d centre = item.required_vec3("centre_m", {-1e4, 1e4});
      const Eigen::Vector3d size = item.required_vec3("size_m", kPositive);
      c.interior = Aabb::from_centre_size(centre, size);
      c.plate_thickness_m = item.optional<double>("plate_thickness_m", default_thickness, {0.001, 0.5});
      if (c.id.empty() && item.has("id")) item.fail("id", "must not be empty");
      for (const Compartment& other : s.compartments) {
        if (!c.id.empty() && other.id == c.id) item.fail("id", "duplicate compartment id '" + c.id + "'");
      }
      s.compartments.push_back(c);
    }
  }

  void read_compartments() {
    config::Section comps = r.root().section("compartments");
    const bool has_grid = comps.has("grid");
    const bool has_list = comps.has("list");
    if (has_grid == has_list) {
      comps.fail("", "give exactly one of 'grid' or 'list'");
      comps.optional_section("grid");
      comps.sequence("list", false);
      comps.optional<double>("plate_thickness_m", 0.0);
      return;
    }
    if (has_grid) {
      read_grid(comps.section("grid"));
    } else {
      const double thickness = comps.optional<double>("plate_thickness_m", 0.02, {0.001, 0.5});
      read_list(comps, thickness);
    }
    check_overlaps(comps);
  }

  void check_overlaps(const config::Section& comps) {
    for (std::size_t i = 0; i < s.compartments.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) {
        const Compartment& a = s.compartments[j];
        const Compartment& b = s.compartments[i];
        if (a.interior.overlaps(b.interior, 1e-9)) {
          comps.fail("", "compartments '" + a.id + "' and '" + b.id + "' overlap");
          continue;
        }
        // Facing interiors closer than a plate would have no wall: refuse rather than guess.
        for (int axis = 0; axis < 3; ++axis) {
          const double gap =
              std::max(b.interior.min[axis] - a.interior.max[axis], a.interior.min[axis] - b.interior.max[axis]);
          bool face_overlap = true;
          for (int other = 0; other < 3; ++other) {
            if (other == axis) continue;
            face_overlap = face_overlap && std::min(a.interior.max[other], b.interior.max[other]) -
                                                   std::max(a.interior.min[other], b.interior.min[other]) >
                                               1e-9;
          }
          if (face_overlap && gap >= -1e-9 && gap < kMinWallGapM) {
            comps.fail("", "compartments '" + a.id + "' and '" + b.id + "' touch: leave at least 1 mm for the wall");
          }
        }
      }
    }
  }

  // Neighbours across a vertical wall: facing interiors along x or y with a gap no wider than a
  // plate, overlapping in the other horizontal axis and in z.
  struct Wall {
    int axis = 0;
    std::size_t lo = 0, hi = 0;
    double span_min = 0, span_max = 0;  // along the other horizontal axis
    double z_min = 0, z_max = 0;
  };
  std::optional<Wall> shared_wall(std::size_t i, std::size_t j) const {
    const Compartment& a = s.compartments[i];
    const Compartment& b = s.compartments[j];
    for (int axis = 0; axis < 2; ++axis) {
      const int u = 1 - axis;
      const double max_gap = std::max(a.plate_thickness_m, b.plate_thickness_m) + 1e-6;
      for (int order = 0; order < 2; ++order) {
        const Compartment& lo = order == 0 ? a : b;
        const Compartment& hi = order == 0 ? b : a;
        const double gap = hi.interior.min[axis] - lo.interior.max[axis];
        if (gap < kMinWallGapM || gap > max_gap) continue;
        Wall w;
        w.axis = axis;
        w.lo = order == 0 ? i : j;
        w.hi = order == 0 ? j : i;
        w.span_min = std::max(a.interior.min[u], b.interior.min[u]);
        w.span_max = std::min(a.interior.max[u], b.interior.max[u]);
        w.z_min = std::max(a.interior.min.z(), b.interior.min.z());
        w.z_max = std::min(a.interior.max.z(), b.interior.max.z());
        if (w.span_max - w.span_min > 1e-6 && w.z_max - w.z_min > 1e-6) return w;
      }
    }
    return std::nullopt;
  }

  struct OpeningParams {
    OpeningKind kind = OpeningKind::kManhole;
    double width_m = 0, height_m = 0, offset_m = 0, sill_m = 0, corner_radius_m = 0;
  };

  OpeningParams read_opening_params(config::Section& item) {
    OpeningParams p;
    const std::string type = item.required_choice("type", {"manhole", "large"});
    p.kind = type == "large" ? OpeningKind::kLarge : OpeningKind::kManhole;
    p.width_m = item.required<double>("width_m", kPositive);
    p.height_m = item.required<double>("height_m", kPositive);
    p.offset_m = item.optional<double>("offset_m", 0.0, {-1e4, 1e4});
    p.sill_m = item.optional<double>("sill_m", p.kind == OpeningKind::kManhole ? 0.5 : 0.0, kNonNegative);
    p.corner_radius_m = item.optional<double>("corner_radius_m", 0.0, kNonNegative);
    if (p.corner_radius_m > 0.5 * std::min(p.width_m, p.height_m) + 1e-9) {
      item.fail("corner_radius_m", "must be at most half the smaller of width_m and height_m");
      p.corner_radius_m = 0;
    }
    return p;
  }

  // Places an opening on the wall between i and j; false (with an issue at `item`) if it does not fit.
  bool place_opening(const config::Section& item, std::size_t i, std::size_t j, const OpeningParams& p) {
    const auto wall = shared_wall(i, j);
    const std::string pair = "'" + s.compartments[i].id + "' and '" + s.compartments[j].id + "'";
    if (!wall) {
      item.fail("between", pair + " are not neighbours: they share no wall for an opening");
      return false;
    }
    const double span = wall->span_max - wall->span_min;
    const double wall_height = wall->z_max - wall->z_min;
    bool ok = true;
    if (p.width_m > span + 1e-9) {
      item.fail("width_m", "opening " + std::to_string(p.width_m) + " m is wider than the wall between " + pair + " (" +
                               std::to_string(span) + " m)");
      ok = false;
    } else if (std::abs(p.offset_m) + 0.5 * p.width_m > 0.5 * span + 1e-9) {
      item.fail("offset_m", "the opening reaches past the end of the wall between " + pair);
      ok = false;
    }
    if (p.sill_m + p.height_m > wall_height + 1e-9) {
      item.fail("height_m", "sill_m + height_m exceeds the height of the wall between " + pair + " (" +
                                std::to_string(wall_height) + " m)");
      ok = false;
    }
    if (!ok) return false;
    Opening o;
    o.kind = p.kind;
    o.a = wall->lo;
    o.b = wall->hi;
    o.width_m = p.width_m;
    o.height_m = p.height_m;
    o.offset_m = p.offset_m;
    o.sill_m = p.sill_m;
    o.corner_radius_m = p.corner_radius_m;
    o.axis = wall->axis;
    o.wall_min_m = s.compartments[o.a].interior.max[o.axis];
    o.wall_max_m = s.compartments[o.b].interior.min[o.axis];
    const int u = 1 - o.axis;
    o.centre_m[o.axis] = 0.5 * (o.wall_min_m + o.wall_max_m);
    o.centre_m[u] = 0.5 * (wall->span_min + wall->span_max) + p.offset_m;
    o.centre_m.z() = wall->z_min + p.sill_m + 0.5 * p.height_m;
    for (const Opening& other : s.openings) {
      if (other.axis == o.axis && other.hole_box().overlaps(o.hole_box().expanded(0.01))) {
        item.fail("", "the opening between " + pair + " overlaps another opening in the same wall");
        return false;
      }
    }
    s.openings.push_back(o);
    return true;
  }

  void read_openings() {
    for (config::Section item : r.root().sequence("openings", false)) {
      const bool all = item.optional<bool>("all_neighbours", false);
      const bool has_between = item.has("between");
      const std::vector<std::string> between = item.optional<std::vector<std::string>>("between", {});
      const OpeningParams p = read_opening_params(item);
      if (all == has_between) {
        item.fail("", "give exactly one of 'between: [A, B]' or 'all_neighbours: true'");
        continue;
      }
      if (all) {
        for (std::size_t i = 0; i < s.compartments.size(); ++i) {
          for (std::size_t j = i + 1; j < s.compartments.size(); ++j) {
            if (shared_wall(i, j)) place_opening(item, i, j, p);
          }
        }
        continue;
      }
      if (between.size() != 2) {
        if (!between.empty()) item.fail("between", "expected two compartment ids [A, B]");
        continue;
      }
      const auto i = s.find(between[0]);
      const auto j = s.find(between[1]);
      if (!i || !j) {
        item.fail("between", "unknown compartment id '" + (!i ? between[0] : between[1]) + "'");
        continue;
      }
      if (*i == *j) {
        item.fail("between", "an opening joins two different compartments");
        continue;
      }
      place_opening(item, *i, *j, p);
    }
  }

  void read_structure() {
    auto sec = r.root().optional_section("structure");
    if (!sec) return;
    StructureSpec& st = s.structure;
    st.access_depth_m = sec->optional<double>("access_depth_m", st.access_depth_m, {0.0, 10.0});
    st.access_margin_m = sec->optional<double>("access_margin_m", st.access_margin_m, {0.0, 2.0});
    if (auto l = sec->optional_section("longitudinals")) {
      LongitudinalSpec v;
      v.spacing_m = l->optional<double>("spacing_m", v.spacing_m, {0.1, 10.0});
      v.profile = l->optional_choice("profile", "L", {"L", "bulb"}) == "bulb" ? ProfileKind::kBulb : ProfileKind::kL;
      v.web_height_m = l->optional<double>("web_height_m", v.web_height_m, {0.02, 1.0});
      v.web_thickness_m = l->optional<double>("web_thickness_m", v.web_thickness_m, {0.002, 0.1});
      v.flange_width_m = l->optional<double>("flange_width_m", v.flange_width_m, {0.005, 0.5});
      v.flange_thickness_m = l->optional<double>("flange_thickness_m", v.flange_thickness_m, {0.002, 0.1});
      v.on_floor = l->optional<bool>("on_floor", v.on_floor);
      v.on_ceiling = l->optional<bool>("on_ceiling", v.on_ceiling);
      v.on_side_walls = l->optional<bool>("on_side_walls", v.on_side_walls);
      st.longitudinals = v;
    }
    if (auto w = sec->optional_section("web_frames")) {
      WebFrameSpec v;
      v.spacing_m = w->optional<double>("spacing_m", v.spacing_m, {0.3, 20.0});
      v.depth_m = w->optional<double>("depth_m", v.depth_m, {0.05, 2.0});
      v.thickness_m = w->optional<double>("thickness_m", v.thickness_m, {0.002, 0.1});
      v.hole_length_m = w->optional<double>("hole_length_m", v.hole_length_m, {0.0, 5.0});
      v.hole_height_m = w->optional<double>("hole_height_m", v.hole_height_m, {0.0, 2.0});
      v.hole_spacing_m = w->optional<double>("hole_spacing_m", v.hole_spacing_m, {0.05, 10.0});
      v.cutout_clearance_m = w->optional<double>("cutout_clearance_m", v.cutout_clearance_m, {0.0, 0.5});
      if (v.hole_height_m >= v.depth_m) w->fail("hole_height_m", "must be smaller than depth_m");
      if (v.hole_length_m >= v.hole_spacing_m && v.hole_length_m > 0)
        w->fail("hole_length_m", "must be smaller than hole_spacing_m");
      st.web_frames = v;
    }
    if (auto b = sec->optional_section("brackets")) {
      BracketSpec v;
      v.leg_m = b->optional<double>("leg_m", v.leg_m, {0.02, 2.0});
      v.thickness_m = b->optional<double>("thickness_m", v.thickness_m, {0.002, 0.1});
      st.brackets = v;
    }
    if (auto f = sec->optional_section("stiffeners")) {
      StiffenerSpec v;
      v.spacing_m = f->optional<double>("spacing_m", v.spacing_m, {0.1, 10.0});
      v.depth_m = f->optional<double>("depth_m", v.depth_m, {0.01, 1.0});
      v.thickness_m = f->optional<double>("thickness_m", v.thickness_m, {0.002, 0.1});
      st.stiffeners = v;
    }
    if (auto a = sec->optional_section("anodes")) {
      AnodeSpec v;
      v.per_compartment = a->optional<int>("per_compartment", v.per_compartment, {0, 100});
      v.size_m = a->optional_vec3("size_m", v.size_m, {0.01, 2.0});
      st.anodes = v;
    }
    if (st.brackets && (!st.longitudinals || !st.web_frames)) {
      sec->fail("brackets", "brackets join longitudinals to web frames: give both of those too");
    }
  }

  void read_geometry() {
    auto sec = r.root().optional_section("geometry");
    if (!sec) return;
    s.generated_geometry = sec->optional<bool>("generated", true);
    for (config::Section m : sec->sequence("meshes", false)) {
      MeshSpec spec;
      const std::string file = m.required<std::string>("file");
      spec.file = resolve_relative(base_dir, file);
      const std::string label = m.optional<std::string>("label", "plate");
      if (auto l = label_from_name(label)) {
        spec.label = *l;
      } else {
        m.fail("label", "unknown label '" + label + "' (plate, longitudinal, web_frame, bracket, stiffener, anode)");
      }
      spec.scale = m.optional<double>("scale", 1.0, {1e-6, 1e6});
      spec.offset_m = m.optional_vec3("offset_m", Eigen::Vector3d::Zero(), {-1e4, 1e4});
      spec.rotation_rpy_deg = m.optional_vec3("rotation_rpy_deg", Eigen::Vector3d::Zero(), {-360, 360});
      if (!file.empty() && !std::filesystem::exists(spec.file)) {
        m.fail("file", "mesh file not found: " + spec.file.string());
      }
      s.meshes.push_back(spec);
    }
    if (!s.generated_geometry && s.meshes.empty()) {
      sec->fail("generated", "with no generated geometry the scenario needs at least one mesh");
    }
  }

  void read_mission() {
    config::Section m = r.root().section("mission");
    MissionSpec& ms = s.mission;
    ms.start_position_m = m.required_vec3("start_position_m", {-1e4, 1e4});
    ms.start_yaw_rad = m.optional<double>("start_yaw_deg", 0.0, {-360, 360}) * kDegToRad;
    ms.delta_min_m = m.optional<double>("delta_min_m", ms.delta_min_m, {0.0, 20.0});
    ms.delta_max_m = m.required<double>("delta_max_m", {0.05, 20.0});
    ms.nominal_speed_mps = m.optional<double>("nominal_speed_mps", ms.nominal_speed_mps, {0.05, 10.0});
    ms.max_flight_height_m = m.optional<double>("max_flight_height_m", ms.max_flight_height_m, {-1e4, 1e9});
    ms.inspect_floor = m.optional<bool>("inspect_floor", false);
    ms.blueprint_centre_error_m = m.optional<double>("blueprint_centre_error_m", 0.0, {0.0, 10.0});
    ms.blueprint_size_error_m = m.optional<double>("blueprint_size_error_m", 0.0, {0.0, 10.0});
    for (config::Section item : m.sequence("blueprint_errors", false)) {
      BlueprintError e;
      e.compartment = item.required<std::string>("compartment");
      e.centre_offset_m = item.optional_vec3("centre_offset_m", e.centre_offset_m, {-5.0, 5.0});
      e.size_scale = item.optional_vec3("size_scale", e.size_scale, {0.5, 2.0});
      if (!e.compartment.empty() && !s.find(e.compartment)) {
        item.fail("compartment", "unknown compartment id '" + e.compartment + "'");
        continue;
      }
      const bool repeated = std::any_of(ms.blueprint_errors.begin(), ms.blueprint_errors.end(),
                                        [&](const BlueprintError& o) { return o.compartment == e.compartment; });
      if (repeated) {
        item.fail("compartment", "'" + e.compartment + "' already has a blueprint error");
        continue;
      }
      ms.blueprint_errors.push_back(e);
    }
    const std::vector<std::string> default_labels = {"plate",   "longitudinal", "web_frame",
                                                     "bracket", "stiffener",    "anode"};
    for (const std::string& name : m.optional<std::vector<std::string>>("inspect_labels", default_labels)) {
      if (auto l = label_from_name(name)) {
        if (std::find(ms.inspect_labels.begin(), ms.inspect_labels.end(), *l) == ms.inspect_labels.end())
          ms.inspect_labels.push_back(*l);
      } else {
        m.fail("inspect_labels", "unknown label '" + name + "'");
      }
    }
    if (ms.delta_min_m >= ms.delta_max_m && m.has("delta_max_m")) {
      m.fail("delta_min_m", "must be smaller than delta_max_m");
    }
    if (m.has("start_position_m") && !s.compartments.empty()) {
      if (const std::string why = s.start_problem(ms.start_position_m); !why.empty()) m.fail("start_position_m", why);
    }
  }

  void read_sensors() {
    auto sec = r.root().optional_section("sensors");
    if (!sec) {
      s.lidar.metadata = default_lidar_metadata();
      return;
    }
    if (auto l = sec->optional_section("lidar")) {
      LidarSpec& v = s.lidar;
      const std::string meta = l->optional<std::string>("metadata", "");
      v.metadata = meta.empty() ? default_lidar_metadata() : resolve_relative(base_dir, meta);
      v.columns = l->optional<int>("columns", v.columns, {512, 2048});
      v.rate_hz = l->optional<int>("rate_hz", v.rate_hz, {10, 20});
      if (v.columns != 512 && v.columns != 1024 && v.columns != 2048) l->fail("columns", "must be 512, 1024 or 2048");
      if (v.rate_hz != 10 && v.rate_hz != 20) l->fail("rate_hz", "must be 10 or 20");
      if (v.columns == 2048 && v.rate_hz == 20) l->fail("rate_hz", "the OS0 has no 2048x20 mode");
      v.range_noise_sigma_m = l->optional<double>("range_noise_sigma_m", v.range_noise_sigma_m, {0.0, 1.0});
      v.min_range_m = l->optional<double>("min_range_m", v.min_range_m, {0.0, 10.0});
      v.max_range_m = l->optional<double>("max_range_m", v.max_range_m, {0.5, 500.0});
      if (v.min_range_m >= v.max_range_m) l->fail("min_range_m", "must be smaller than max_range_m");
      v.mount_xyz_m = l->optional_vec3("mount_xyz_m", v.mount_xyz_m, {-2, 2});
      v.mount_rpy_deg = l->optional_vec3("mount_rpy_deg", v.mount_rpy_deg, {-360, 360});
    } else {
      s.lidar.metadata = default_lidar_metadata();
    }
    if (!std::filesystem::exists(s.lidar.metadata)) {
      sec->fail("lidar", "LiDAR metadata not found: " + s.lidar.metadata.string());
    }
    if (auto i = sec->optional_section("imu")) {
      ImuSpec& v = s.imu;
      v.rate_hz = i->optional<double>("rate_hz", v.rate_hz, {200, 800});
      v.accel_noise_density = i->optional<double>("accel_noise_density", v.accel_noise_density, {0, 1});
      v.gyro_noise_density = i->optional<double>("gyro_noise_density", v.gyro_noise_density, {0, 1});
      v.accel_bias_walk = i->optional<double>("accel_bias_walk", v.accel_bias_walk, {0, 1});
      v.gyro_bias_walk = i->optional<double>("gyro_bias_walk", v.gyro_bias_walk, {0, 1});
    }
    if (auto c = sec->optional_section("camera")) {
      CameraSpec& v = s.camera;
      v.rate_hz = c->optional<double>("rate_hz", v.rate_hz, {0.1, 100});
      v.hfov_deg = c->optional<double>("hfov_deg", v.hfov_deg, {1, 179});
      v.vfov_deg = c->optional<double>("vfov_deg", v.vfov_deg, {1, 179});
      v.pitch_up_deg = c->optional<double>("pitch_up_deg", v.pitch_up_deg, {-90, 90});
      v.mount_xyz_m = c->optional_vec3("mount_xyz_m", v.mount_xyz_m, {-2, 2});
    }
    if (auto o = sec->optional_section("odometry")) {
      OdometrySpec& v = s.odometry;
      v.rate_hz = o->optional<double>("rate_hz", v.rate_hz, {1, 400});
      v.position_noise_sigma_m = o->optional<double>("position_noise_sigma_m", v.position_noise_sigma_m, {0, 1});
      v.yaw_noise_sigma_rad = o->optional<double>("yaw_noise_sigma_rad", v.yaw_noise_sigma_rad, {0, 1});
    }
  }

  void read_vehicle() {
    auto sec = r.root().optional_section("vehicle");
    if (!sec) return;
    VehicleSpec& v = s.vehicle;
    v.physics_rate_hz = sec->optional<double>("physics_rate_hz", v.physics_rate_hz, {200, 2000});
    v.mass_kg = sec->optional<double>("mass_kg", v.mass_kg, {0.05, 100});
    v.box_size_m = sec->optional_vec3("box_size_m", v.box_size_m, {0.01, 5});
    v.max_speed_xy_mps = sec->optional<double>("max_speed_xy_mps", v.max_speed_xy_mps, {0.05, 30});
    v.max_speed_up_mps = sec->optional<double>("max_speed_up_mps", v.max_speed_up_mps, {0.05, 30});
    v.max_speed_down_mps = sec->optional<double>("max_speed_down_mps", v.max_speed_down_mps, {0.05, 30});
    v.max_accel_xy_mps2 = sec->optional<double>("max_accel_xy_mps2", v.max_accel_xy_mps2, {0.1, 50});
    v.max_accel_z_mps2 = sec->optional<double>("max_accel_z_mps2", v.max_accel_z_mps2, {0.1, 50});
    v.max_tilt_deg = sec->optional<double>("max_tilt_deg", v.max_tilt_deg, {1, 80});
    v.max_yaw_rate_deg_s = sec->optional<double>("max_yaw_rate_deg_s", v.max_yaw_rate_deg_s, {1, 1000});
    v.position_gain_xy = sec->optional<double>("position_gain_xy", v.position_gain_xy, {0, 20});
    v.position_gain_z = sec->optional<double>("position_gain_z", v.position_gain_z, {0, 20});
    v.velocity_p_xy = sec->optional<double>("velocity_p_xy", v.velocity_p_xy, {0, 50});
    v.velocity_i_xy = sec->optional<double>("velocity_i_xy", v.velocity_i_xy, {0, 50});
    v.velocity_d_xy = sec->optional<double>("velocity_d_xy", v.velocity_d_xy, {0, 50});
    v.velocity_p_z = sec->optional<double>("velocity_p_z", v.velocity_p_z, {0, 50});
    v.velocity_i_z = sec->optional<double>("velocity_i_z", v.velocity_i_z, {0, 50});
    v.velocity_d_z = sec->optional<double>("velocity_d_z", v.velocity_d_z, {0, 50});
    v.attitude_time_constant_s =
        sec->optional<double>("attitude_time_constant_s", v.attitude_time_constant_s, {0.005, 2});
    v.thrust_time_constant_s = sec->optional<double>("thrust_time_constant_s", v.thrust_time_constant_s, {0.001, 2});
    v.yaw_gain = sec->optional<double>("yaw_gain", v.yaw_gain, {0, 50});
    v.drag_per_s = sec->optional<double>("drag_per_s", v.drag_per_s, {0, 10});
    v.disturbance_accel_sigma_mps2 =
        sec->optional<double>("disturbance_accel_sigma_mps2", v.disturbance_accel_sigma_mps2, {0, 10});
    v.disturbance_time_constant_s =
        sec->optional<double>("disturbance_time_constant_s", v.disturbance_time_constant_s, {0.01, 100});
    v.contact_tolerance_m = sec->optional<double>("contact_tolerance_m", v.contact_tolerance_m, {0, 0.1});
  }

  void read_battery() {
    auto sec = r.root().optional_section("battery");
    if (!sec) return;
    BatterySpec& b = s.battery;
    b.capacity_mah = sec->optional<double>("capacity_mah", b.capacity_mah, {10, 1e6});
    b.cells = sec->optional<int>("cells", b.cells, {1, 14});
    b.hover_power_w = sec->optional<double>("hover_power_w", b.hover_power_w, {1, 1e5});
    b.speed_power_w_per_mps2 = sec->optional<double>("speed_power_w_per_mps2", b.speed_power_w_per_mps2, {0, 1e4});
    b.reserve_fraction = sec->optional<double>("reserve_fraction", b.reserve_fraction, {0, 0.9});
  }

  void read_ground_truth() {
    auto sec = r.root().optional_section("ground_truth");
    if (!sec) return;
    GroundTruthSpec& g = s.ground_truth;
    g.sample_density_per_m2 = sec->optional<double>("sample_density_per_m2", g.sample_density_per_m2, {1, 10000});
    g.pose_grid_m = sec->optional<double>("pose_grid_m", g.pose_grid_m, {0.05, 2});
    g.pose_clearance_m = sec->optional<double>("pose_clearance_m", g.pose_clearance_m, {0, 2});
    g.pose_yaw_step_deg = sec->optional<double>("pose_yaw_step_deg", g.pose_yaw_step_deg, {0, 90});
    if (g.pose_yaw_step_deg > 0 && g.pose_yaw_step_deg < 5) {
      sec->fail("pose_yaw_step_deg", "must be 0 (the yaw free, the box axis-aligned) or in [5, 90] degrees");
    }
  }

  void read_all() {
    s.name = r.root().required<std::string>("name");
    s.seed = static_cast<std::uint64_t>(r.root().optional<std::int64_t>("seed", 1, {0, 9.0e15}));
    read_compartments();
    read_openings();
    read_geometry();
    read_structure();
    read_vehicle();  // before the mission: the start check uses the robot box
    read_mission();
    read_sensors();
    read_battery();
    read_ground_truth();
    r.root().reject_unknown_keys();
  }
};

}  // namespace

const char* label_name(Label label) { return kLabelNames[static_cast<std::size_t>(label)]; }

std::optional<Label> label_from_name(const std::string& name) {
  for (std::size_t i = 0; i < kLabelCount; ++i) {
    if (name == kLabelNames[i]) return static_cast<Label>(i);
  }
  return std::nullopt;
}

Aabb Opening::hole_box() const {
  const int u = 1 - axis;
  Aabb box;
  box.min[axis] = wall_min_m;
  box.max[axis] = wall_max_m;
  box.min[u] = centre_m[u] - 0.5 * width_m;
  box.max[u] = centre_m[u] + 0.5 * width_m;
  box.min.z() = centre_m.z() - 0.5 * height_m;
  box.max.z() = centre_m.z() + 0.5 * height_m;
  return box;
}

std::optional<std::size_t> Scenario::find(const std::string& id) const {
  for (std::size_t i = 0; i < compartments.size(); ++i) {
    if (compartments[i].id == id) return i;
  }
  return std::nullopt;
}

std::string Scenario::start_problem(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d half = 0.5 * vehicle.box_size_m;
  bool inside = false;
  for (const Compartment& c : compartments) {
    const Aabb free{c.interior.min + half, c.interior.max - half};
    inside = inside || free.contains(p);
  }
  if (!inside) return "the robot box does not fit inside a compartment at the start";
  if (p.z() > mission.max_flight_height_m) return "the start is above max_flight_height_m";
  return {};
}

std::optional<std::size_t> Scenario::compartment_at(const Eigen::Vector3d& p, double margin) const {
  for (std::size_t i = 0; i < compartments.size(); ++i) {
    if (compartments[i].interior.contains(p, margin)) return i;
  }
  return std::nullopt;
}

Aabb Scenario::bounds() const {
  if (compartments.empty()) return {};
  Aabb box{Eigen::Vector3d::Constant(1e300), Eigen::Vector3d::Constant(-1e300)};
  for (const Compartment& c : compartments) {
    box.min = box.min.cwiseMin(c.interior.expanded(c.plate_thickness_m).min);
    box.max = box.max.cwiseMax(c.interior.expanded(c.plate_thickness_m).max);
  }
  return box;
}

Blueprint Scenario::blueprint() const {
  Blueprint bp;
  Rng rng(derive_seed(seed, 100));
  for (const Compartment& c : compartments) {
    BlueprintCompartment b;
    b.id = c.id;
    b.centre_m = c.interior.centre();
    b.size_m = c.interior.size();
    for (int k = 0; k < 3; ++k) {
      b.centre_m[k] += rng.normal(mission.blueprint_centre_error_m);
      b.size_m[k] = std::max(0.1, b.size_m[k] + rng.normal(mission.blueprint_size_error_m));
    }
    for (const BlueprintError& e : mission.blueprint_errors) {
      if (e.compartment != c.id) continue;
      b.centre_m += e.centre_offset_m;
      b.size_m = b.size_m.cwiseProduct(e.size_scale);
    }
    bp.compartments.push_back(b);
  }
  for (const Opening& o : openings) {
    const BlueprintConnection conn{compartments[o.a].id, compartments[o.b].id, o.kind};
    const bool known = std::any_of(bp.connections.begin(), bp.connections.end(), [&](const BlueprintConnection& c) {
      return c.a == conn.a && c.b == conn.b && c.kind == conn.kind;
    });
    if (!known) bp.connections.push_back(conn);
  }
  return bp;
}

std::filesystem::path builtin_scenario_dir() {
  if (const char* dir = std::getenv("BALLAST_SCENARIO_DIR"); dir != nullptr && *dir != '\0') return dir;
  return source_root() / "src" / "sim" / "scenarios";
}

std::vector<std::string> builtin_scenario_names() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(builtin_scenario_dir(), ec)) {
    if (entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::filesystem::path resolve_scenario(const std::string& name_or_path) {
  const std::filesystem::path p(name_or_path);
  if (name_or_path.find('/') != std::string::npos || p.extension() == ".yaml" || p.extension() == ".yml") return p;
  return builtin_scenario_dir() / (name_or_path + ".yaml");
}

Result<Scenario> parse_scenario(const std::string& text, const std::string& name,
                                const std::filesystem::path& base_dir) {
  auto doc = config::Document::parse(text, name);
  if (!doc.ok()) return doc.error();
  config::Reader reader(*doc);
  Loader loader{reader, base_dir, {}};
  loader.read_all();
  if (!reader.ok()) return Error{reader.message()};
  return std::move(loader.s);
}

Result<Scenario> load_scenario(const std::filesystem::path& path) {
  auto doc = config::Document::load(path.string());
  if (!doc.ok()) return doc.error();
  config::Reader reader(*doc);
  Loader loader{reader, path.parent_path(), {}};
  loader.read_all();
  if (!reader.ok()) return Error{reader.message()};
  loader.s.file = path;
  return std::move(loader.s);
}

}  // namespace ballast::sim
