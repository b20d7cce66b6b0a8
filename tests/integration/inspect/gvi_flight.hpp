#pragma once
// Shared by the GVI flight tests (tests/integration/inspect) and the trade-off bench (ballast-bench gvi_flight):
// survey a compartment, plan Algorithm 1 on the robot's own map, fly it in the lockstep simulator, plan the
// residual on the updated map and fly that, measuring the camera's ground-truth coverage after every pass.
// No GoogleTest here: results are returned, the callers assert or print them.
//
// Ground truth (src/sim/ground_truth.hpp): a surface sample is *inspectable* when some pose of a 0.25 m grid
// (inside a compartment, under the scenario's height cap) at some heading (every 15°) — the robot box turned to it
// 0.1 m clear of the world — has the sample in its camera's frustum (on its mount) within δ_max, unoccluded. The
// coverage here is restricted to one compartment: V_C samples whose free side (2 mm off the face along its normal) lies
// in the compartment's interior, inspectable, and seen by the real camera frustum (85° × 64°, 10 frames/s, true
// triangles for occlusion) within δ_max.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <limits>
#include <string>
#include <vector>

#include "autonomy/mission_runner.hpp"
#include "mission/explore/path_ops.hpp"
#include "mission/inspect/gvi_planner.hpp"
#include "mission/map/queries.hpp"
#include "mission/map/ray.hpp"
#include "sim/ground_truth.hpp"
#include "sim/scenario.hpp"
#include "sitl/harness.hpp"

namespace ballast::test::gvi {

struct Coverage {
  double inspectable_m2 = 0.0;
  double seen_m2 = 0.0;
  std::array<double, sim::kLabelCount> missed_m2{};  ///< inspectable but not seen, per label
  double missed_above_cap_m2 = 0.0;                  ///< ... of it on surfaces above the height cap
  /// ... by what the robot's map holds at the surface (the voxel just behind it): [0] not occupied (unmapped,
  /// or carved free), [1] occupied but not seen within δ_max by the map's camera model, [2] occupied and seen
  /// within δ_max — the map believes it inspected. (With a map only; else zero.)
  std::array<double, 3> missed_by_map_m2{};
  /// ... by the way the surface faces: [0] up (normal z > 0.7), [1] down (< −0.7), [2] sideways.
  std::array<double, 3> missed_by_facing_m2{};
  /// ... of missed_by_map_m2[1] (the map knows it unseen), by height in the compartment: [0] within 0.3 m of
  /// its floor, [1] within 0.5 m of its ceiling, [2] between.
  std::array<double, 3> known_unseen_by_height_m2{};
  [[nodiscard]] double ratio() const { return inspectable_m2 > 0.0 ? seen_m2 / inspectable_m2 : 0.0; }
};

inline Coverage compartment_coverage(const sim::Simulator& sim, std::size_t compartment,
                                     const map::VoxelMap* map = nullptr) {
  const double delta_max_m = sim.scenario().mission.delta_max_m;
  const sim::Aabb& interior = sim.scenario().compartments[compartment].interior;
  const double cap_m = sim.scenario().mission.max_flight_height_m;
  const auto& samples = sim.samples().samples();
  const auto& inspectable = sim.inspectable().inspectable;
  const auto& seen = sim.seen_distance_m();
  Coverage c;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const sim::SurfaceSample& s = samples[i];
    if (!s.in_vc || inspectable[i] == 0) continue;
    const Eigen::Vector3d free_side = (s.position_m + 0.002f * s.normal).cast<double>();
    if (!interior.contains(free_side)) continue;
    const auto a = static_cast<double>(s.area_m2);
    c.inspectable_m2 += a;
    if (std::isfinite(seen[i])) {
      c.seen_m2 += a;
    } else {
      c.missed_m2[static_cast<std::size_t>(s.label)] += a;
      if (static_cast<double>(s.position_m.z()) > cap_m) c.missed_above_cap_m2 += a;
      const float nz = s.normal.z();
      c.missed_by_facing_m2[nz > 0.7F ? 0 : (nz < -0.7F ? 1 : 2)] += a;
      if (map != nullptr) {
        const Eigen::Vector3d behind = (s.position_m - 0.005F * s.normal).cast<double>();
        map::Index3 cell;
        std::size_t k = 0;
        if (map->grid().index_of(behind, &cell)) {
          const map::VoxelIndex v = map->grid().linear(cell);
          if (map->occupancy(v) == map::Occupancy::kOccupied) k = map->view_distance_m(v) <= delta_max_m ? 2 : 1;
        }
        c.missed_by_map_m2[k] += a;
        if (k == 1) {
          const double z = static_cast<double>(s.position_m.z());
          c.known_unseen_by_height_m2[z < interior.min.z() + 0.3 ? 0 : (z > interior.max.z() - 0.5 ? 1 : 2)] += a;
        }
      }
    }
  }
  return c;
}

/// Why the planner did not cover what it missed (a diagnostic for the bench, BALLAST_GVI_WITNESS=1): for every
/// missed inspectable V_C sample of the compartment, the ground truth's *witnesses* (sim::WitnessSearch: the
/// candidate poses and headings from which it sees the sample) are checked against the robot's map, as the planner
/// would: [0] no witness (not inspectable after all: cannot happen), [1] every witness puts the planner's box
/// (`robot`, at the body centre) in collision, unknown or outside on the map, and the bare box too (the map's
/// voxels, not the margin), [2] ... the planner's box but not the bare box (the margin), [3] a witness where the box
/// is free but the ray on the map from its camera to the sample's voxel meets another occupied voxel first (the map
/// hides it), [4] a witness where the box is free and that ray reaches the voxel first (the candidates, headings or
/// the selection missed it). Area m², split by what the map holds at the sample (Coverage::missed_by_map_m2's
/// classes). The best class over the witnesses counts.
struct WitnessBreakdown {
  std::array<std::array<double, 5>, 3> area_m2{};
  /// Of the map-ray-hidden area, by the nearest blocking voxel over the witnesses: its Chebyshev distance to the
  /// target voxel 1, 2, 3 or more; [3]: no witness's ray met an occupied voxel (it left the map first).
  std::array<double, 4> hidden_by_blocker_m2{};
};

inline WitnessBreakdown witness_breakdown(const sitl::Harness& h, std::size_t compartment, const map::RobotBox& robot) {
  const sim::Simulator& sim = h.simulator();
  const sim::Scenario& sc = sim.scenario();
  const map::VoxelMap& map = h.map();
  const double delta_max = sc.mission.delta_max_m;
  const sim::Aabb& interior = sc.compartments[compartment].interior;
  const auto& samples = sim.samples().samples();
  const auto& inspectable = sim.inspectable().inspectable;
  const auto& seen = sim.seen_distance_m();
  const sim::WitnessSearch search(sc, sim.ray_scene(), sim.collision_world());
  map::RobotBox bare = robot;
  bare.margin_m = 0.0;
  WitnessBreakdown out;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const sim::SurfaceSample& s = samples[i];
    if (!s.in_vc || inspectable[i] == 0 || std::isfinite(seen[i])) continue;
    const Eigen::Vector3d q = (s.position_m + sim::kSurfaceOffsetM * s.normal).cast<double>();
    if (!interior.contains(q)) continue;
    const Eigen::Vector3d behind = (s.position_m - 0.005F * s.normal).cast<double>();
    map::Index3 target_cell;
    std::size_t k = 0;
    map::VoxelIndex target = 0;
    const bool in_map = map.grid().index_of(behind, &target_cell);
    if (in_map) {
      target = map.grid().linear(target_cell);
      if (map.occupancy(target) == map::Occupancy::kOccupied) k = map.view_distance_m(target) <= delta_max ? 2 : 1;
    }
    int best = 0;
    std::int32_t nearest_blocker = std::numeric_limits<std::int32_t>::max();
    search.for_each_witness(s, [&](const sim::Witness& w) {
      int cls = 1;
      if (map::box_collision(map, w.body_m, robot) == map::CollisionStatus::kFree) {
        cls = 3;
        bool reached = false;
        if (in_map) {
          const map::GridRay ray =
              map::make_grid_ray(map.grid().to_grid(w.camera_m), map.grid().to_grid(behind), &map.grid().dims());
          map::walk_grid_ray(ray, [&](const map::Index3& v) {
            const map::VoxelIndex li = map.grid().linear(v);
            if (map.occupancy(li) != map::Occupancy::kOccupied) return true;
            reached = li == target;
            if (!reached) {
              const std::int32_t d = std::max(
                  {std::abs(v.x - target_cell.x), std::abs(v.y - target_cell.y), std::abs(v.z - target_cell.z)});
              nearest_blocker = std::min(nearest_blocker, d);
            }
            return false;
          });
        }
        if (reached) cls = 4;
      } else if (map::box_collision(map, w.body_m, bare) == map::CollisionStatus::kFree) {
        cls = 2;
      }
      best = std::max(best, cls);
      return best < 4;
    });
    out.area_m2[k][static_cast<std::size_t>(best)] += static_cast<double>(s.area_m2);
    if (best == 3 && k > 0) {
      const bool blocked = nearest_blocker != std::numeric_limits<std::int32_t>::max();
      out.hidden_by_blocker_m2[blocked ? static_cast<std::size_t>(std::min(nearest_blocker, 3) - 1) : 3U] +=
          static_cast<double>(s.area_m2);
    }
  }
  return out;
}

inline std::string missed_by_label(const Coverage& c) {
  std::string out;
  for (std::size_t l = 0; l < sim::kLabelCount; ++l) {
    if (c.missed_m2[l] <= 0.0) continue;
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s%s %.3f", out.empty() ? "" : ", ", sim::label_name(static_cast<sim::Label>(l)),
                  c.missed_m2[l]);
    out += buf;
  }
  return out.empty() ? "nothing" : out;
}

/// The GVI settings the mission uses (docs/planning.md, GVI "Parameters"), from the
/// scenario's mission spec and the harness's robot, camera and guidance.
inline mission::GviConfig mission_config(const sitl::Harness& h) {
  const sim::MissionSpec& m = h.scenario().mission;
  mission::GviConfig c;
  c.delta_max_m = m.delta_max_m;
  c.max_height_m = m.max_flight_height_m;
  c.robot = h.robot_box();
  c.body_to_camera = h.body_to_camera();
  c.nominal_speed_mps = m.nominal_speed_mps;
  c = mission::with_mission_settings(c, h.map().grid().resolution_m());
  // The tour is refined for the guidance the mission flies it with (MissionRunner::create does the same; applied
  // to the harness's guidance, which use_mission_gvi_guidance may have set already: the same fields, the same result).
  c.order_guidance = autonomy::gvi_guidance(h.guidance(), autonomy::MissionConfig{});
  return c;
}

/// Guidance as the mission flies GVI paths (autonomy::gvi_guidance with MissionConfig's gvi_… fields: corner arcs,
/// accelerations, cross-track gain, braking into stops), for the flights that follow: call after the survey.
inline void use_mission_gvi_guidance(sitl::Harness& h) {
  const Status s = h.set_guidance(autonomy::gvi_guidance(h.guidance(), autonomy::MissionConfig{}));
  if (!s.ok()) std::fprintf(stderr, "[ gvi ] mission guidance refused: %s\n", s.error().message.c_str());
}

/// V_C in the robot's map: every occupied voxel but the floor's (mission.inspect_floor false), the floor being
/// where the blueprint puts it, with what stands on it kept as the mission keeps it (MissionConfig::gvi_keep_risers).
inline map::SurfaceFilter vc_filter(const sitl::Harness& h, const map::Aabb& prior) {
  map::SurfaceFilter f;
  if (!h.scenario().mission.inspect_floor) {
    f.exclude_z_band(prior.min_m.z() - 10.0, prior.min_m.z() + 1.5 * h.map().grid().resolution_m());
    f.keep_risers(autonomy::MissionConfig{}.gvi_keep_risers);  // as the mission plans
  }
  return f;
}

inline mission::Path polyline(std::initializer_list<Eigen::Vector3d> points) {
  mission::Path p;
  for (const Eigen::Vector3d& q : points) {
    mission::Waypoint w;
    w.position_enu_m = q;
    p.push_back(w);
  }
  return p;
}

inline map::Aabb prior_of(const sitl::Harness& h, std::size_t compartment) {
  const sim::Blueprint blueprint = h.blueprint();
  const sim::BlueprintCompartment& bc = blueprint.compartments[compartment];
  return map::Aabb::from_center_size(bc.centre_m, bc.size_m);
}

struct Pass {
  bool planned = false;
  std::string error;  ///< the planner's, when not planned
  mission::GviStats stats;
  std::size_t waypoints = 0;
  std::size_t stops = 0;
  double tsp_cost = 0.0;            ///< the ordering's objective (s with a yaw rate, m without)
  double tsp_flight_model_s = 0.0;  ///< with refine_order_passes: the TSP order's modelled flight (s)
  double flight_model_s = 0.0;      ///< ... and the flown order's
  double turn_total_rad = 0.0;      ///< Σ |Δyaw| between consecutive viewpoint visits
  double max_waypoint_z_m = -std::numeric_limits<double>::infinity();
  /// Every segment of the path passed the swept-box check on the map when planned. The first may pass with
  /// the bare box (no margin) when the robot starts within its margin of a surface: build_graph's rule.
  bool free_when_planned = true;
  std::size_t first_blocked_segment = 0;  ///< 1-based index of the first segment that failed (0: none)
  bool first_leg_bare_box = false;        ///< the first segment needed the bare-box rule
  double planning_ms = 0.0;
  sitl::FlightResult flight;
  Coverage after;
  // The realised plan: of the elements the visits' sets held, how many the map holds seen within δ_max − the gain
  // margin after the flight, seen only in the margin, no longer occupied, and occupied but unseen; and of this
  // plan's coverable voxels, how many the previous pass's plan did not have (new in the map, or newly in view).
  std::vector<map::VoxelIndex> coverable_voxels;
  std::size_t promised_seen = 0;
  std::size_t promised_seen_in_margin = 0;
  std::size_t promised_freed = 0;
  std::size_t promised_unseen = 0;
  std::size_t coverable_new = 0;
  std::size_t promised_still_visible = 0;  ///< of the unseen: still visible and unseen from a visit's pose now
};

struct Inspection {
  Coverage before;  ///< after the survey, before GVI
  std::vector<Pass> passes;
  std::size_t collisions = 0;
  [[nodiscard]] double flight_s() const {
    double s = 0.0;
    for (const Pass& p : passes) s += 1e-9 * static_cast<double>(p.flight.duration_ns);
    return s;
  }
  [[nodiscard]] double path_m() const {
    double m = 0.0;
    for (const Pass& p : passes) m += p.stats.path_m;
    return m;
  }
  [[nodiscard]] const Coverage& final_coverage() const { return passes.empty() ? before : passes.back().after; }
};

/// GVI of compartment `index`: up to `max_passes` plans on the robot's map, each flown at once; a pass after the
/// first plans only the residual (the map's camera coverage holds what the earlier flights saw), and the loop
/// ends early when a plan comes back empty (nothing left worth a viewpoint) or a flight fails.
/// The camera model of the harness with one ray every 12 px for the planner's gains (see with_mission_settings).
inline map::CameraRays gain_rays(const sitl::Harness& h) {
  map::CameraModel model = h.camera_rays().model();
  model.pixel_step_px = 12;
  return map::CameraRays::create(model).value();
}

inline Inspection inspect(sitl::Harness& h, std::size_t index, const mission::GviConfig& config, int max_passes) {
  Inspection out;
  const map::CameraRays rays = gain_rays(h);
  out.before = compartment_coverage(h.simulator(), index, &h.map());
  const map::Aabb prior = prior_of(h, index);
  auto planner = mission::GviPlanner::create(h.map().grid(), prior.size_m(), rays.directions_camera().size(), config);
  if (!planner.ok()) {
    Pass p;
    p.error = planner.error().message;
    out.passes.push_back(p);
    return out;
  }
  for (int pass = 0; pass < max_passes; ++pass) {
    Pass p;
    const auto t0 = std::chrono::steady_clock::now();
    auto plan = planner->plan(h.map(), rays, vc_filter(h, prior), prior, h.pose().position);
    p.planning_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!plan.ok()) {
      p.error = plan.error().message;
      out.passes.push_back(p);
      break;
    }
    p.planned = true;
    p.stats = plan->stats;
    if (plan->path.empty()) break;  // nothing left to see: no pass
    std::vector<Eigen::Vector3d> poly;
    for (const mission::Waypoint& w : plan->path) {
      poly.push_back(w.position_enu_m);
      p.max_waypoint_z_m = std::max(p.max_waypoint_z_m, w.position_enu_m.z());
      p.stops += w.stop ? 1U : 0U;
    }
    p.waypoints = plan->path.size();
    p.tsp_cost = plan->order.tsp_cost;
    p.tsp_flight_model_s = plan->order.tsp_flight_model_s;
    p.flight_model_s = plan->order.flight_model_s;
    for (std::size_t v = 1; v < plan->visit_waypoints.size(); ++v) {
      p.turn_total_rad += std::abs(ballast::wrap_angle_rad(plan->path[plan->visit_waypoints[v]].yaw_rad -
                                                           plan->path[plan->visit_waypoints[v - 1]].yaw_rad));
    }
    for (std::size_t i = 1; i < poly.size() && p.first_blocked_segment == 0; ++i) {
      const auto free = [&](const map::RobotBox& box, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
        return map::segment_collision(h.map(), a, b, box) == map::CollisionStatus::kFree;
      };
      if (free(config.robot, poly[i - 1], poly[i])) continue;
      map::RobotBox bare = config.robot;
      bare.margin_m = 0.0;
      const bool robot_within_margin =
          map::box_collision(h.map(), poly[0], config.robot) != map::CollisionStatus::kFree;
      if (i == 1 && robot_within_margin && free(bare, poly[0], poly[1])) {
        p.first_leg_bare_box = true;
        continue;
      }
      p.first_blocked_segment = i;
    }
    p.free_when_planned = p.first_blocked_segment == 0;
    if (const char* dump = std::getenv("BALLAST_GVI_DUMP")) {  // debugging: the planned path, one waypoint a line
      if (std::FILE* f = std::fopen(dump, "w")) {
        for (const mission::Waypoint& w : plan->path) {
          std::fprintf(f, "%.4f %.4f %.4f %.5f %d %.4f %d %.3f %.4f\n", w.position_enu_m.x(), w.position_enu_m.y(),
                       w.position_enu_m.z(), w.yaw_rad, w.stop ? 1 : 0, w.max_speed_mps,
                       w.yaw_mode == mission::YawMode::kFixed ? 1 : 0, w.dwell_s, w.blend_tolerance_m);
        }
        std::fclose(f);
      }
    }
    // What the plan counted on: every element of the visits' sets (and, for the next pass, every element a
    // reachable viewpoint would see) by map voxel.
    std::vector<map::VoxelIndex> promised;
    {
      const mission::CoverSets& sets = planner->gain_sets();
      const auto& voxels = planner->gain_voxels();
      std::vector<std::uint8_t> in(sets.element_count, 0);
      for (const std::int32_t vp : plan->visit_viewpoints) {
        if (vp < 0 || static_cast<std::size_t>(vp) >= sets.set_count()) continue;
        for (const std::uint32_t e : sets.set(static_cast<std::size_t>(vp))) in[e] = 1;
      }
      for (std::uint32_t e = 0; e < sets.element_count; ++e) {
        if (in[e] != 0) promised.push_back(voxels[e]);
      }
      std::vector<map::VoxelIndex> coverable;
      for (std::size_t vp = 0; vp < sets.set_count(); ++vp) {
        for (const std::uint32_t e : sets.set(vp)) coverable.push_back(voxels[e]);
      }
      std::sort(coverable.begin(), coverable.end());
      coverable.erase(std::unique(coverable.begin(), coverable.end()), coverable.end());
      p.coverable_voxels = std::move(coverable);
    }
    p.flight = h.fly(plan->path, 600 * kNsPerS);
    p.after = compartment_coverage(h.simulator(), index, &h.map());
    const double seen_within = config.delta_max_m - config.gain_distance_margin_m;
    for (const map::VoxelIndex v : promised) {
      const double d = h.map().view_distance_m(v);
      if (d <= seen_within) {
        ++p.promised_seen;
      } else if (d <= config.delta_max_m) {
        ++p.promised_seen_in_margin;
      } else if (h.map().occupancy(v) != map::Occupancy::kOccupied) {
        ++p.promised_freed;
      } else {
        ++p.promised_unseen;
      }
    }
    {  // the unseen promised elements: still visible (unseen) from their visit's planned camera pose now?
      map::VoxelSet still(h.map().voxel_count(), 1 << 18);
      std::vector<std::uint8_t> unseen_promised(h.map().voxel_count(), 0);
      for (const map::VoxelIndex v : promised) {
        if (h.map().view_distance_m(v) > config.delta_max_m && h.map().occupancy(v) == map::Occupancy::kOccupied) {
          unseen_promised[v] = 1;
        }
      }
      std::vector<std::uint8_t> visible_now(h.map().voxel_count(), 0);
      const auto& vps = planner->viewpoints();
      for (const std::int32_t vp : plan->visit_viewpoints) {
        if (vp < 0 || static_cast<std::size_t>(vp) >= vps.size()) continue;
        const Pose cam = Pose::from_position_yaw(vps[static_cast<std::size_t>(vp)].position_enu_m,
                                                 vps[static_cast<std::size_t>(vp)].yaw_rad)
                             .compose(config.body_to_camera);
        map::visual_gain(h.map(), rays, cam, seen_within, vc_filter(h, prior), still);
        for (std::size_t k = 0; k < still.size(); ++k) visible_now[still.indices()[k]] = 1;
      }
      std::size_t n_still = 0;
      std::size_t shown = 0;
      for (const map::VoxelIndex v : promised) {
        if (unseen_promised[v] == 0) continue;
        if (visible_now[v] != 0) ++n_still;
        if (shown < 12 && std::getenv("BALLAST_GVI_REALISED") != nullptr) {
          const Eigen::Vector3d c = h.map().grid().center_of(v);
          std::printf("[ gvi ]       unseen promised voxel (%.3f, %.3f, %.3f) visible from its viewpoint now %d\n",
                      c.x(), c.y(), c.z(), visible_now[v]);
          ++shown;
        }
      }
      p.promised_still_visible = n_still;
    }
    if (!out.passes.empty()) {
      const auto& prev = out.passes.back().coverable_voxels;
      for (const map::VoxelIndex v : p.coverable_voxels) {
        if (!std::binary_search(prev.begin(), prev.end(), v)) ++p.coverable_new;
      }
    }
    out.passes.push_back(p);
    if (p.flight.outcome != sitl::FlightOutcome::kCompleted) break;
  }
  out.collisions = h.collisions();
  return out;
}

/// Whether every pass's planned path was free on the map it was planned on (else the first blocked segment).
inline std::string p_free_note(const Inspection& r) {
  std::string note;
  for (std::size_t i = 0; i < r.passes.size(); ++i) {
    if (r.passes[i].planned && !r.passes[i].free_when_planned) {
      note += "; pass " + std::to_string(i + 1) + " planned through a blocked segment " +
              std::to_string(r.passes[i].first_blocked_segment);
    }
  }
  return note;
}

inline void print(const sitl::Harness& h, const std::string& compartment, const Inspection& r,
                  std::size_t witness_compartment = 0, const map::RobotBox* witness_robot = nullptr) {
  std::printf("[ gvi ] %s %s: coverage of the inspectable V_C after the survey %.2f %% (%.2f m2 inspectable)\n",
              h.scenario().name.c_str(), compartment.c_str(), 100.0 * r.before.ratio(), r.before.inspectable_m2);
  for (std::size_t i = 0; i < r.passes.size(); ++i) {
    const Pass& p = r.passes[i];
    if (!p.planned) {
      std::printf("[ gvi ]   pass %zu: no plan (%s)\n", i + 1, p.error.c_str());
      continue;
    }
    std::printf(
        "[ gvi ]   pass %zu: viewpoints %u (+%u boundary, unreachable %d), graph %u/%u, selected %u, path %.1f m, "
        "%zu stops, plan %.0f ms, flight %.1f s (%s), coverage %.2f %%, missed m2: %s (%.3f above the cap)\n",
        i + 1, p.stats.viewpoints, p.stats.viewpoint.boundary_points, p.stats.extension.viewpoints_unreachable,
        p.stats.graph_vertices, p.stats.graph_edges, p.stats.selected, p.stats.path_m, p.stops, p.planning_ms,
        1e-9 * static_cast<double>(p.flight.duration_ns), sitl::to_string(p.flight.outcome), 100.0 * p.after.ratio(),
        missed_by_label(p.after).c_str(), p.after.missed_above_cap_m2);
    std::printf(
        "[ gvi ]     the plan realised: of %zu elements its visits see, after the flight seen %zu, seen only within "
        "the "
        "margin %zu, freed %zu, unseen %zu (still visible from a visit's planned pose %zu); coverable %zu, of them new "
        "since the previous plan %zu\n",
        p.promised_seen + p.promised_seen_in_margin + p.promised_freed + p.promised_unseen, p.promised_seen,
        p.promised_seen_in_margin, p.promised_freed, p.promised_unseen, p.promised_still_visible,
        p.coverable_voxels.size(), p.coverable_new);
    const Coverage& a = p.after;
    std::printf(
        "[ gvi ]     missed m2 by the map there: not occupied %.3f, occupied unseen %.3f, occupied and seen within "
        "delta_max %.3f (of the unseen: floor 0.3 m %.3f, ceiling 0.5 m %.3f, between %.3f); by facing: up %.3f, "
        "down %.3f, sideways %.3f\n",
        a.missed_by_map_m2[0], a.missed_by_map_m2[1], a.missed_by_map_m2[2], a.known_unseen_by_height_m2[0],
        a.known_unseen_by_height_m2[1], a.known_unseen_by_height_m2[2], a.missed_by_facing_m2[0],
        a.missed_by_facing_m2[1], a.missed_by_facing_m2[2]);
    if (i + 1 == r.passes.size() && std::getenv("BALLAST_GVI_WITNESS") != nullptr && witness_robot != nullptr) {
      const WitnessBreakdown w = witness_breakdown(h, witness_compartment, *witness_robot);
      static const char* const kMap[3] = {"not occupied", "occupied unseen", "occupied and seen"};
      for (std::size_t m = 0; m < 3; ++m) {
        std::printf(
            "[ gvi ]     witnesses, %s: none %.3f, map box blocked %.3f, margin blocked %.3f, map ray hidden %.3f, "
            "reachable %.3f\n",
            kMap[m], w.area_m2[m][0], w.area_m2[m][1], w.area_m2[m][2], w.area_m2[m][3], w.area_m2[m][4]);
      }
      std::printf(
          "[ gvi ]     map ray hidden (occupied), by the nearest blocker's distance in voxels: 1 %.3f, 2 %.3f, "
          "3+ %.3f, no blocker %.3f\n",
          w.hidden_by_blocker_m2[0], w.hidden_by_blocker_m2[1], w.hidden_by_blocker_m2[2], w.hidden_by_blocker_m2[3]);
    }
  }
  std::printf("[ gvi ]   total: %zu passes, path %.1f m, GVI flight %.1f s, coverage %.2f %%, collisions %zu\n",
              r.passes.size(), r.path_m(), r.flight_s(), 100.0 * r.final_coverage().ratio(), r.collisions);
  for (const sim::CollisionEvent& e : h.simulator().collisions()) {
    std::printf("[ gvi ]   collision at %.2f s: %s at (%.3f, %.3f, %.3f), body at (%.3f, %.3f, %.3f), %.2f m/s%s\n",
                ns_to_seconds(e.stamp_ns), sim::label_name(e.label), e.contact_point_m.x(), e.contact_point_m.y(),
                e.contact_point_m.z(), e.robot_position_m.x(), e.robot_position_m.y(), e.robot_position_m.z(),
                e.speed_mps, p_free_note(r).c_str());
  }
}

}  // namespace ballast::test::gvi
