// ballast-bench gvi_flight — the GVI coverage / flight-time trade-off, measured in the lockstep simulator on
// ground truth (issue 7): for each variant of the planner's settings, a fresh harness on the scenario, the same
// scripted survey of the compartment, then GVI passes (plan on the robot's map, fly, plan the residual, fly ...)
// exactly as tests/integration/inspect does. One JSON line per variant and pass count:
//   {"bench":"gvi_flight","variant":…,"passes":…,"selected":…,"stops":…,"path_m":…,"flight_s":…,"coverage":…}
// flight_s is simulated time (what the mission budget counts), coverage the share of the compartment's
// inspectable V_C seen within δ_max. The baseline is the variant "paper" (every viewpoint a stop, one heading,
// distance-ordered), measured in the same run.
//
//   build/bin/ballast-bench gvi_flight [--scenario sim18] [--compartment K1] [--resolution 0.1]
//                                      [--columns 512] [--passes 2] [--corner-sharpness 4] [--max-accel 1]
//                                      [--lateral-accel 1] [--corner-blend 0] [--blend-tolerance 0.02]
//                                      [--max-lag 0] [--cross-track-gain 0] [--stop-accel 0]
//                                      [--max-yaw-rate 0.8] [--arc-speed space|parameter] [--variant NAME]...
#include "integration/inspect/gvi_flight.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "bench/bench_registry.hpp"

namespace ballast::bench {
namespace {

struct Variant {
  const char* name;
  const char* summary;
  void (*apply)(mission::GviConfig&);
};

// Corner rounding of the flown-through tour (session 5): cut, Chaikin passes, overshoot check, the legs' yaw rate.
void rounded(mission::GviConfig& c, double cut_m, std::int32_t passes, double overshoot_m, double yaw_rate_radps) {
  c.corner_cut_m = cut_m;
  c.corner_passes = passes;
  c.corner_overshoot_m = overshoot_m;
  c.yaw_rate_radps = yaw_rate_radps;
}

// The mission configuration (test::gvi::mission_config) is the reference point; each variant changes it.
const Variant kVariants[] = {
    {"paper", "one ESDF heading per point, δ_min from the scenario, every viewpoint a stop with 0.3 s dwell",
     [](mission::GviConfig& c) {
       mission::GviConfig paper;
       paper.max_height_m = c.max_height_m;
       paper.delta_max_m = c.delta_max_m;
       paper.robot = c.robot;
       paper.body_to_camera = c.body_to_camera;
       c = paper;
     }},
    {"stops", "the previous test configuration: 4 headings, 0.3 m grid, δ_min 0.25, stops, no boundary layers",
     [](mission::GviConfig& c) {
       c.boundary_layers = false;
       c.grid_spacing_m = 0.3;
       c.gain_distance_margin_m = 0.0;
       c.yaw_rate_radps = 0.0;
       c.stop_at_viewpoints = true;
     }},
    {"mission", "the recommended configuration", [](mission::GviConfig&) {}},
    {"seen_own_mark", "mission with a voxel seen only by its own camera mark (map::SeenRule::kOwnMark)",
     [](mission::GviConfig& c) { c.gain_seen_rule = map::SeenRule::kOwnMark; }},
    {"seen_surface", "mission with a voxel seen also through the freed voxel in front (map::SeenRule::kSurface)",
     [](mission::GviConfig& c) { c.gain_seen_rule = map::SeenRule::kSurface; }},
    {"margin_half", "mission with half the turning box's margin across and in height (a measure, not safe)",
     [](mission::GviConfig& c) {
       c.robot.size_m.z() -= c.robot.margin_m;
       c.robot.margin_m *= 0.5;
     }},
    {"height_margin_half", "mission with half the turning box's margin in height only (a measure)",
     [](mission::GviConfig& c) { c.robot.size_m.z() -= c.robot.margin_m; }},
    {"across_margin_half", "mission with half the turning box's margin across only (a measure)",
     [](mission::GviConfig& c) {
       c.robot.size_m.z() += c.robot.margin_m;
       c.robot.margin_m *= 0.5;
     }},
    {"layer_step_0.01", "mission with the boundary layers searched every 0.01 m",
     [](mission::GviConfig& c) { c.boundary_layer_step_m = 0.01; }},
    {"refine_0.001", "mission with the boundary layers refined to 0.001 m",
     [](mission::GviConfig& c) { c.boundary_layer_refine_m = 0.001; }},
    {"no_refine", "mission with the boundary layers on the step's lattice (boundary_layer_refine_m 0)",
     [](mission::GviConfig& c) { c.boundary_layer_refine_m = 0.0; }},
    {"square_box", "mission with the axis-aligned box (the body not turned; a measure, not safe)",
     [](mission::GviConfig& c) {
       const double side = std::sqrt(0.5) * c.robot.size_m.x();
       c.robot.size_m.x() = side;
       c.robot.size_m.y() = side;
     }},
    {"grid_0.25", "mission on a 0.25 m grid", [](mission::GviConfig& c) { c.grid_spacing_m = 0.25; }},
    {"faces", "mission with gains by voxel face (gains_by_face)",
     [](mission::GviConfig& c) { c.gains_by_face = true; }},
    {"rounded", "mission with corners rounded 0.1 m back (2 passes) where 0.2 m beyond is free, 0.6 rad/s caps",
     [](mission::GviConfig& c) { rounded(c, 0.1, 2, 0.2, 0.6); }},
    {"no_boundary", "mission without the boundary layers", [](mission::GviConfig& c) { c.boundary_layers = false; }},
    {"no_margin", "mission without the gain distance margin",
     [](mission::GviConfig& c) { c.gain_distance_margin_m = 0.0; }},
    {"distance_order", "mission ordered by distance (yaw_rate_radps 0: a stop wherever the yaw changes)",
     [](mission::GviConfig& c) { c.yaw_rate_radps = 0.0; }},
    {"grid_0.5", "mission on a 0.5 m grid", [](mission::GviConfig& c) { c.grid_spacing_m = 0.5; }},
    {"one_heading", "mission with one (ESDF) heading per point", [](mission::GviConfig& c) { c.yaws_per_point = 1; }},
    {"two_headings", "mission with two headings per point", [](mission::GviConfig& c) { c.yaws_per_point = 2; }},
    {"visit_stops", "mission with every viewpoint a stop (0.1 s dwell): the plan's poses flown exactly (a measure)",
     [](mission::GviConfig& c) {
       c.stop_at_viewpoints = true;
       c.viewpoint_dwell_s = 0.1;
     }},
    {"no_cap_ring",
     "mission without the ring of viewpoints under a height cap (cap_ring_spacing_m 0; before session 20)",
     [](mission::GviConfig& c) { c.cap_ring_spacing_m = 0.0; }},
    {"cap_ring_0.1", "mission with the cap ring every 0.1 m (0.2 m in the mission)",
     [](mission::GviConfig& c) { c.cap_ring_spacing_m = 0.1; }},
    {"min_gain_x4", "mission with 4 × Γ_v,min", [](mission::GviConfig& c) { c.min_gain_voxels *= 4; }},
    {"staggered_ceiling", "mission with a second, staggered ceiling layer (boundary_layer_staggered)",
     [](mission::GviConfig& c) { c.boundary_layer_staggered = true; }},
    {"min_gain_quarter", "mission with Γ_v,min / 4 (at least 1 voxel)",
     [](mission::GviConfig& c) { c.min_gain_voxels = std::max<std::uint32_t>(1, c.min_gain_voxels / 4); }},
    {"distance_term", "mission with order_distance_weight 1 (time + distance)",
     [](mission::GviConfig& c) { c.order_distance_weight = 1.0; }},
    {"yaw_0.8", "mission planning with guidance's full 0.8 rad/s",
     [](mission::GviConfig& c) { c.yaw_rate_radps = 0.8; }},
    {"yaw_0.6", "mission planning legs for 0.6 rad/s (guidance turns at 0.8: the heading is reached earlier)",
     [](mission::GviConfig& c) { c.yaw_rate_radps = 0.6; }},
    {"yaw_0.5", "mission planning legs for 0.5 rad/s", [](mission::GviConfig& c) { c.yaw_rate_radps = 0.5; }},
    {"accel_1", "mission ordered by rest-to-rest leg times at 1 m/s²",
     [](mission::GviConfig& c) { c.order_accel_mps2 = 1.0; }},
    {"accel_2", "mission ordered by rest-to-rest leg times at 2 m/s²",
     [](mission::GviConfig& c) { c.order_accel_mps2 = 2.0; }},
    {"round_0.1", "mission with corners rounded 0.1 m back, 2 passes",
     [](mission::GviConfig& c) { rounded(c, 0.1, 2, 0.0, 0.7); }},
    {"round_0.2", "mission with corners rounded 0.2 m back, 2 passes",
     [](mission::GviConfig& c) { rounded(c, 0.2, 2, 0.0, 0.7); }},
    {"round_0.05", "mission with corners rounded 0.05 m back, 2 passes",
     [](mission::GviConfig& c) { rounded(c, 0.05, 2, 0.0, 0.7); }},
    {"round_0.1_yaw_0.5", "mission with corners rounded 0.1 m back, 2 passes, legs capped for 0.5 rad/s",
     [](mission::GviConfig& c) { rounded(c, 0.1, 2, 0.0, 0.5); }},
    {"round_0.2_yaw_0.5", "mission with corners rounded 0.2 m back, 2 passes, legs capped for 0.5 rad/s",
     [](mission::GviConfig& c) { rounded(c, 0.2, 2, 0.0, 0.5); }},
    {"round_0.1_yaw_0.6", "mission with corners rounded 0.1 m back, 2 passes, legs capped for 0.6 rad/s",
     [](mission::GviConfig& c) { rounded(c, 0.1, 2, 0.0, 0.6); }},
    {"refined", "mission with the TSP's order refined by the modelled flight (refine_order_passes 20)",
     [](mission::GviConfig& c) { c.refine_order_passes = 20; }},
    {"refined_k20", "refined with 20 neighbours per node",
     [](mission::GviConfig& c) {
       c.refine_order_passes = 20;
       c.refine_order_neighbours = 20;
     }},
    {"prune_path", "mission with viewpoints dropped that the legs between the others already see",
     [](mission::GviConfig& c) { c.prune_seen_from_path = true; }},
    {"prune_path_0.15", "prune_path sampling the legs every 0.15 m",
     [](mission::GviConfig& c) {
       c.prune_seen_from_path = true;
       c.path_sample_spacing_m = 0.15;
     }},
    {"prune_path_0.15_x2", "prune_path sampling every 0.15 m, an element seen from two samples",
     [](mission::GviConfig& c) {
       c.prune_seen_from_path = true;
       c.path_sample_spacing_m = 0.15;
       c.path_sample_min_hits = 2;
     }},
    {"prune_path_0.1_x3", "prune_path sampling every 0.1 m, an element seen from three samples",
     [](mission::GviConfig& c) {
       c.prune_seen_from_path = true;
       c.path_sample_spacing_m = 0.1;
       c.path_sample_min_hits = 3;
     }},
    {"arcs_0.1", "mission with corner arcs widened to 0.1 m at every corner, the viewpoints' too, where free",
     [](mission::GviConfig& c) {
       c.corner_arc_tolerance_m = 0.1;
       c.corner_arc_visits = mission::VisitArcs::kWiden;
     }},
    {"arcs_0.15", "arcs_0.1 at 0.15 m",
     [](mission::GviConfig& c) {
       c.corner_arc_tolerance_m = 0.15;
       c.corner_arc_visits = mission::VisitArcs::kWiden;
     }},
    {"arcs_0.1_through", "arcs_0.1 with the viewpoints' corners moved out so the arcs pass through them",
     [](mission::GviConfig& c) {
       c.corner_arc_tolerance_m = 0.1;
       c.corner_arc_visits = mission::VisitArcs::kThrough;
     }},
    {"arcs_0.15_through", "arcs_0.15 with the viewpoints' corners moved out so the arcs pass through them",
     [](mission::GviConfig& c) {
       c.corner_arc_tolerance_m = 0.15;
       c.corner_arc_visits = mission::VisitArcs::kThrough;
     }},
    {"arcs_0.15_between", "corner arcs widened to 0.15 m between the viewpoints only (theirs kept)",
     [](mission::GviConfig& c) {
       c.corner_arc_tolerance_m = 0.15;
       c.corner_arc_visits = mission::VisitArcs::kKeep;
     }},
    {"arcs_0.1_checked", "corner arcs widened to 0.1 m, at a viewpoint where its arc still sees 95 % of its own share",
     [](mission::GviConfig& c) {
       c.corner_arc_tolerance_m = 0.1;
       c.corner_arc_visits = mission::VisitArcs::kChecked;
     }},
    {"arcs_0.15_checked", "arcs_0.15 checked at the viewpoints (95 %)",
     [](mission::GviConfig& c) {
       c.corner_arc_tolerance_m = 0.15;
       c.corner_arc_visits = mission::VisitArcs::kChecked;
     }},
    {"arcs_0.15_checked_90", "arcs_0.15 checked at the viewpoints (90 %)",
     [](mission::GviConfig& c) {
       c.corner_arc_tolerance_m = 0.15;
       c.corner_arc_visits = mission::VisitArcs::kChecked;
       c.corner_arc_visit_share = 0.9;
     }},
    {"relocate", "arcs_0.1 with the visits relocated nearer their tour neighbours (relocate_passes 3)",
     [](mission::GviConfig& c) {
       c.relocate_passes = 3;
       c.corner_arc_tolerance_m = 0.1;
       c.corner_arc_visits = mission::VisitArcs::kWiden;
     }},
    {"relocate_no_arcs", "relocate without widened arcs",
     [](mission::GviConfig& c) {
       c.relocate_passes = 3;
       c.corner_arc_tolerance_m = 0.0;
     }},
    {"arcs_0.2", "arcs_0.1 at 0.2 m",
     [](mission::GviConfig& c) {
       c.corner_arc_tolerance_m = 0.2;
       c.corner_arc_visits = mission::VisitArcs::kWiden;
     }},
    {"round_0.2x3", "mission with corners rounded 0.2 m back, 3 passes",
     [](mission::GviConfig& c) { rounded(c, 0.2, 3, 0.0, 0.7); }},
};

int fail(const std::string& message) {
  std::cerr << "gvi_flight bench: " << message << "\n";
  return 1;
}

// --sweep-standoff / --sweep-heights: sweeps along the walls flown without stopping, before GVI (session 20's
// experiment on the "wall sweeps" idea). Per height above the prior's floor (capped), a loop round the prior's
// walls at `standoff_m` inside them, the camera facing the wall beside it (the vehicle flies sideways), a stop
// at each corner to turn to the next wall. Where the planning box is not free on the map the lane steps inwards
// (0.05 m steps, up to 1 m, kept over ±0.4 m along the wall so the bulge is straight-sided). Segments the swept
// box still finds blocked are listed, and flown anyway: the simulator counts contacts.
struct WallLoops {
  mission::Path path;
  std::vector<Eigen::Vector3d> blocked;  ///< ends of the segments not free on the map
};

WallLoops wall_loops(const map::VoxelMap& map, const map::Aabb& prior, double standoff_m,
                     const std::vector<double>& heights_m, double max_height_m, const map::RobotBox& robot) {
  const Eigen::Vector2d corner[4] = {{prior.min_m.x() + standoff_m, prior.min_m.y() + standoff_m},
                                     {prior.max_m.x() - standoff_m, prior.min_m.y() + standoff_m},
                                     {prior.max_m.x() - standoff_m, prior.max_m.y() - standoff_m},
                                     {prior.min_m.x() + standoff_m, prior.max_m.y() - standoff_m}};
  const double facing[4] = {-M_PI / 2, 0.0, M_PI / 2, M_PI};  // south, east, north, west walls
  const Eigen::Vector2d inward[4] = {{0, 1}, {-1, 0}, {0, -1}, {1, 0}};
  constexpr double kStep = 0.1;
  constexpr int kKeep = 4;  // samples either side over which a bulge is kept
  WallLoops out;
  auto add = [&out](const Eigen::Vector2d& xy, double z, double yaw, bool stop) {
    mission::Waypoint w;
    w.position_enu_m = Eigen::Vector3d(xy.x(), xy.y(), z);
    w.yaw_mode = mission::YawMode::kFixed;
    w.yaw_rad = yaw;
    w.stop = stop;
    out.path.push_back(w);
  };
  for (const double h : heights_m) {
    const double z = std::min(prior.min_m.z() + h, max_height_m);
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d a = corner[k];
      const Eigen::Vector2d b = corner[(k + 1) % 4];
      const double length = (b - a).norm();
      const Eigen::Vector2d t = (b - a) / length;
      const int n = std::max(1, static_cast<int>(std::ceil(length / kStep)));
      std::vector<double> offset(static_cast<std::size_t>(n) + 1, 0.0);
      for (int i = 0; i <= n; ++i) {
        const Eigen::Vector2d q = a + (length * i / n) * t;
        double o = 0.0;
        while (o < 1.0 &&
               map::box_collision(map, Eigen::Vector3d(q.x() + o * inward[k].x(), q.y() + o * inward[k].y(), z),
                                  robot) != map::CollisionStatus::kFree) {
          o += 0.05;
        }
        offset[static_cast<std::size_t>(i)] = o;
      }
      std::vector<double> kept(offset.size(), 0.0);
      for (int i = 0; i <= n; ++i) {
        for (int j = std::max(0, i - kKeep); j <= std::min(n, i + kKeep); ++j) {
          kept[static_cast<std::size_t>(i)] =
              std::max(kept[static_cast<std::size_t>(i)], offset[static_cast<std::size_t>(j)]);
        }
      }
      add(a + kept[0] * inward[k], z, facing[k], true);  // the corner: turn to this wall at rest
      for (int i = 1; i <= n; ++i) {
        const auto u = static_cast<std::size_t>(i);
        if (i == n || kept[u] != kept[u - 1] || kept[u] != kept[u + 1]) {
          add(a + (length * i / n) * t + kept[u] * inward[k], z, facing[k], false);
        }
      }
    }
  }
  for (std::size_t i = 1; i < out.path.size(); ++i) {
    if (map::segment_collision(map, out.path[i - 1].position_enu_m, out.path[i].position_enu_m, robot) !=
        map::CollisionStatus::kFree) {
      out.blocked.push_back(out.path[i].position_enu_m);
    }
  }
  return out;
}

int run_gvi_flight_bench(const std::vector<std::string>& args) {
  std::string scenario_name = "sim18";
  std::string compartment = "K1";
  double resolution_m = 0.1;
  int columns = 512;
  int passes = 2;
  double corner_sharpness = mission::GuidanceConfig{}.corner_sharpness;
  double lateral_accel = mission::GuidanceConfig{}.max_lateral_accel_mps2;
  double max_accel = mission::GuidanceConfig{}.max_accel_mps2;
  double corner_blend = mission::GuidanceConfig{}.corner_blend_m;
  double blend_tolerance = mission::GuidanceConfig{}.corner_blend_tolerance_m;
  double max_lag = mission::GuidanceConfig{}.max_lag_m;
  double cross_track_gain = mission::GuidanceConfig{}.cross_track_gain_per_s;
  double max_yaw_rate = 0.0;  // 0: guidance's own, and the plan's legs for the variant's rate
  double stop_accel = mission::GuidanceConfig{}.stop_accel_mps2;
  double speed = 0.0;           // 0: the scenario's nominal speed
  double height_margin = -1.0;  // < 0: the mission's (the robot box's whole margin above and below)
  bool arc_in_space = mission::GuidanceConfig{}.arc_speed_in_space;
  double sweep_standoff = 0.0;  // > 0: wall loops (wall_loops) at this standoff before GVI
  std::vector<double> sweep_heights;
  std::vector<std::string> wanted;
  // A value that is not a finite number is refused by name (std::stod would throw out of the bench).
  std::string bad_value;
  auto number = [&bad_value](const std::string& name, const std::string& text) {
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
      if (bad_value.empty()) bad_value = name + " '" + text + "' is not a number";
      return 0.0;
    }
    return v;
  };
  static const std::string kUsage =
      "--scenario NAME --compartment ID --resolution M --columns N --passes N --corner-sharpness K --max-accel A "
      "--lateral-accel A --corner-blend M --blend-tolerance M --max-lag M --cross-track-gain K --stop-accel A "
      "--max-yaw-rate W --speed V --height-margin M --arc-speed space|parameter --sweep-standoff M "
      "--sweep-heights H,H,... --variant NAME";
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const bool has_value = i + 1 < args.size();
    if (a == "--help" || a == "-h") {
      std::printf(
          "ballast-bench gvi_flight [%s]\n"
          "  surveys one compartment, plans GVI on the robot's map per variant (--variant, repeatable; all\n"
          "  when none), flies each in the lockstep simulator and prints a gvi_flight JSON line per variant\n"
          "  (coverage of the ground truth's inspectable V_C, flight_s, path_m, closest_m, ...).\n"
          "  BALLAST_GVI_WITNESS=1 also prints where the ground truth sees each missed sample from.\n"
          "  --sweep-standoff M --sweep-heights H,...: first fly loops along the walls M inside the prior at each\n"
          "  height H above its floor, the camera facing the wall (a gvi_wall_loops line), then GVI.\nVariants:\n",
          kUsage.c_str());
      for (const Variant& v : kVariants) std::printf("  %-22s %s\n", v.name, v.summary);
      return 0;
    }
    if (a == "--scenario" && has_value) {
      scenario_name = args[++i];
    } else if (a == "--compartment" && has_value) {
      compartment = args[++i];
    } else if (a == "--resolution" && has_value) {
      resolution_m = number(a, args[++i]);
    } else if (a == "--columns" && has_value) {
      columns = static_cast<int>(number(a, args[++i]));
    } else if (a == "--passes" && has_value) {
      passes = std::max(1, static_cast<int>(number(a, args[++i])));
    } else if (a == "--max-accel" && has_value) {
      max_accel = number(a, args[++i]);
    } else if (a == "--corner-sharpness" && has_value) {
      corner_sharpness = number(a, args[++i]);
    } else if (a == "--lateral-accel" && has_value) {
      lateral_accel = number(a, args[++i]);
    } else if (a == "--corner-blend" && has_value) {
      corner_blend = number(a, args[++i]);
    } else if (a == "--blend-tolerance" && has_value) {
      blend_tolerance = number(a, args[++i]);
    } else if (a == "--arc-speed" && has_value) {
      const std::string& mode = args[++i];
      if (mode != "space" && mode != "parameter" && bad_value.empty()) {
        bad_value = "--arc-speed '" + mode + "' is neither space nor parameter";
      }
      arc_in_space = mode == "space";
    } else if (a == "--height-margin" && has_value) {
      height_margin = number(a, args[++i]);
    } else if (a == "--speed" && has_value) {
      speed = number(a, args[++i]);
    } else if (a == "--max-lag" && has_value) {
      max_lag = number(a, args[++i]);
    } else if (a == "--cross-track-gain" && has_value) {
      cross_track_gain = number(a, args[++i]);
    } else if (a == "--stop-accel" && has_value) {
      stop_accel = number(a, args[++i]);
    } else if (a == "--max-yaw-rate" && has_value) {
      max_yaw_rate = number(a, args[++i]);
    } else if (a == "--sweep-standoff" && has_value) {
      sweep_standoff = number(a, args[++i]);
    } else if (a == "--sweep-heights" && has_value) {
      std::string t = args[++i];
      std::size_t at = 0;
      while (at <= t.size()) {
        const std::size_t comma = t.find(',', at);
        sweep_heights.push_back(number(a, t.substr(at, comma == std::string::npos ? std::string::npos : comma - at)));
        if (comma == std::string::npos) break;
        at = comma + 1;
      }
    } else if (a == "--variant" && has_value) {
      wanted.push_back(args[++i]);
    } else {
      return fail("unknown or incomplete argument '" + a + "' (use " + kUsage + ")");
    }
  }
  if (!bad_value.empty()) return fail(bad_value);
  if (sweep_standoff > 0.0 && sweep_heights.empty()) return fail("--sweep-standoff needs --sweep-heights H,H,...");
  auto loaded = sim::load_scenario(sim::resolve_scenario(scenario_name));
  if (!loaded.ok()) return fail(loaded.error().message);
  sim::Scenario scenario = loaded.value();
  scenario.lidar.columns = static_cast<std::uint32_t>(columns);
  const auto index = scenario.find(compartment);
  if (!index) return fail("no compartment '" + compartment + "' in " + scenario_name);
  // The survey: a loop at 30–70 % of the compartment's box, rising, like the flight tests'.
  const sim::Aabb in = scenario.compartments[*index].interior;
  auto at = [&](double fx, double fy, double z) {
    return Eigen::Vector3d(in.min.x() + fx * in.size().x(), in.min.y() + fy * in.size().y(), z);
  };
  const double z0 = in.min.z();
  const mission::Path loop =
      test::gvi::polyline({at(0.3, 0.34, z0 + 1.2), at(0.7, 0.34, z0 + 1.6), at(0.7, 0.66, z0 + 2.0),
                           at(0.3, 0.66, z0 + 1.6), at(0.3, 0.5, z0 + 1.4)});
  for (const Variant& v : kVariants) {
    if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), v.name) == wanted.end()) continue;
    sitl::HarnessOptions options;
    options.map_resolution_m = resolution_m;
    options.simulator.imu = false;
    auto h = sitl::Harness::create(scenario, options);
    if (!h.ok()) return fail(h.error().message);
    sitl::Harness& harness = **h;
    harness.hover(kNsPerS);
    // The survey with the default guidance: every variant plans on the same map.
    const sitl::FlightResult s = harness.fly(loop, 60 * kNsPerS);
    if (s.outcome != sitl::FlightOutcome::kCompleted) return fail(std::string("survey: ") + to_string(s.outcome));
    mission::GuidanceConfig guidance = harness.guidance();
    guidance.corner_sharpness = corner_sharpness;
    guidance.max_lateral_accel_mps2 = lateral_accel;
    guidance.max_accel_mps2 = max_accel;
    guidance.corner_blend_m = corner_blend;
    guidance.corner_blend_tolerance_m = blend_tolerance;
    guidance.max_lag_m = max_lag;
    guidance.cross_track_gain_per_s = cross_track_gain;
    guidance.stop_accel_mps2 = stop_accel;
    const double default_yaw_rate = guidance.max_yaw_rate_radps;
    if (max_yaw_rate > 0.0) guidance.max_yaw_rate_radps = max_yaw_rate;
    if (speed > 0.0) guidance.nominal_speed_mps = speed;
    guidance.arc_speed_in_space = arc_in_space;
    if (Status g = harness.set_guidance(guidance); !g.ok()) return fail(g.error().message);
    mission::GviConfig config = test::gvi::mission_config(harness);
    config.order_guidance = guidance;  // what flies the path (for the variants that refine the order by it)
    v.apply(config);
    // The plan's legs keep the variant's share of guidance's rate (the mission plans 0.7 for guidance's 0.8).
    if (max_yaw_rate > 0.0) config.yaw_rate_radps *= max_yaw_rate / default_yaw_rate;
    if (height_margin >= 0.0) {  // the planning box's margin above and below the body, in place of the mission's
      config.robot.size_m.z() = harness.robot_box().size_m.z() + 2.0 * (height_margin - config.robot.margin_m);
    }
    if (sweep_standoff > 0.0) {  // the wall loops first; GVI then plans what they left (the map holds their frames)
      const WallLoops loops = wall_loops(harness.map(), test::gvi::prior_of(harness, *index), sweep_standoff,
                                         sweep_heights, config.max_height_m, config.robot);
      for (const Eigen::Vector3d& p : loops.blocked) {
        std::printf("[ sweep ] segment to (%.2f, %.2f, %.2f) not free on the map\n", p.x(), p.y(), p.z());
      }
      const sitl::FlightResult f = harness.fly(loops.path, 300 * kNsPerS);
      const test::gvi::Coverage c = test::gvi::compartment_coverage(harness.simulator(), *index, &harness.map());
      std::printf(
          "{\"bench\":\"gvi_wall_loops\",\"scenario\":\"%s\",\"compartment\":\"%s\",\"standoff_m\":%.2f,"
          "\"loops\":%zu,\"waypoints\":%zu,\"path_m\":%.2f,\"blocked\":%zu,\"flight_s\":%.1f,\"outcome\":\"%s\","
          "\"coverage\":%.4f,\"collisions\":%zu}\n",
          scenario_name.c_str(), compartment.c_str(), sweep_standoff, sweep_heights.size(), loops.path.size(),
          mission::path_length_m(loops.path), loops.blocked.size(), 1e-9 * static_cast<double>(f.duration_ns),
          sitl::to_string(f.outcome), c.ratio(), harness.collisions());
    }
    const test::gvi::Inspection r = test::gvi::inspect(harness, *index, config, passes);
    test::gvi::print(harness, compartment, r, *index, &config.robot);
    double path_m = 0.0;
    double flight_s = 0.0;
    std::uint32_t selected = 0;
    std::size_t stops = 0;
    double max_track_m = 0.0;
    double max_cross_m = 0.0;
    for (std::size_t p = 0; p < r.passes.size(); ++p) {
      const test::gvi::Pass& pass = r.passes[p];
      if (!pass.planned) return fail(v.name + std::string(": ") + pass.error);
      path_m += pass.stats.path_m;
      flight_s += 1e-9 * static_cast<double>(pass.flight.duration_ns);
      selected += pass.stats.selected;
      stops += pass.stops;
      max_track_m = std::max(max_track_m, pass.flight.max_tracking_error_m);
      max_cross_m = std::max(max_cross_m, pass.flight.max_cross_track_m);
      char line[1280];
      std::snprintf(
          line, sizeof line,
          "{\"bench\":\"gvi_flight\",\"scenario\":\"%s\",\"compartment\":\"%s\",\"resolution_m\":%.3f,"
          "\"variant\":\"%s\",\"passes\":%zu,\"selected\":%u,\"stops\":%zu,\"path_m\":%.2f,"
          "\"flight_s\":%.1f,\"coverage\":%.4f,\"collisions\":%zu,\"plan_ms\":%.0f,\"tsp_cost\":%.1f,"
          "\"turn_rad\":%.1f,\"model_s\":%.1f,\"reference_s\":%.1f,\"tsp_model_s\":%.1f,\"max_track_m\":%.3f,\"max_"
          "cross_m\":%.3f,"
          "\"mean_cross_m\":%.3f,\"closest_m\":%.3f,\"arcs_widened\":%u,\"relocated\":%d,"
          "\"corner_sharpness\":%.1f,"
          "\"max_accel\":%.1f,\"lateral_accel\":%.1f,\"corner_blend\":%.2f,\"blend_tolerance\":%.3f,\"max_"
          "lag\":%.2f,\"cross_track_gain\":%.2f,\"stop_accel\":%.2f,\"max_yaw_rate\":%.2f,\"arc_speed\":\"%s\"}",
          scenario_name.c_str(), compartment.c_str(), resolution_m, v.name, p + 1, selected, stops, path_m, flight_s,
          pass.after.ratio(), r.collisions, pass.planning_ms, pass.tsp_cost, pass.turn_total_rad, pass.flight_model_s,
          pass.stats.reference_flight_s, pass.tsp_flight_model_s, max_track_m, max_cross_m,
          pass.flight.mean_cross_track_m, harness.simulator().min_clearance_m(), pass.stats.arcs_widened,
          pass.stats.relocation.swapped + pass.stats.relocation.dropped, corner_sharpness, max_accel, lateral_accel,
          corner_blend, blend_tolerance, max_lag, cross_track_gain, stop_accel, guidance.max_yaw_rate_radps,
          arc_in_space ? "space" : "parameter");
      std::cout << line << "\n" << std::flush;
    }
  }
  return 0;
}

}  // namespace

BALLAST_BENCH_SUITE(gvi_flight, "GVI coverage vs simulated flight time per planner variant (lockstep SITL)",
                    run_gvi_flight_bench);

}  // namespace ballast::bench
