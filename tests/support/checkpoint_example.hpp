#pragma once
// A small valid mission checkpoint for the checkpoint tests and the checkpoint fuzz target: four compartments,
// one manhole with its through path and measured flight, one large opening, two walls without a manhole, and
// the 2 m map it goes with. Header-only, so the fuzz target (which links only the application) can use it.
#include "autonomy/checkpoint.hpp"
#include "mission/map/map_config.hpp"

namespace ballast::test {

inline map::MapConfig checkpoint_map_config() {
  map::MapConfig c;
  c.bounds_world = {{0.0, 0.0, 0.0}, {1.99, 1.99, 1.99}};
  c.margin_m = 0.0;
  c.resolution_m = 0.1;
  c.max_range_m = 5.0;
  return c;
}

inline autonomy::Checkpoint checkpoint_example() {
  autonomy::Checkpoint c;
  c.scenario = "four_rooms.yaml";
  c.seed = 11;
  c.resolution_m = 0.1;
  c.sortie = 2;
  c.mission_time_s = 482.0;
  c.path_length_m = 230.5;
  c.digest = 0x1234abcdULL;
  c.states = {mission::CompartmentState::kInspected, mission::CompartmentState::kExplored,
              mission::CompartmentState::kInspected, mission::CompartmentState::kUnvisited};
  c.manholes_traversed = 3;
  c.step_clears = 1;
  c.compartment_seconds = {102.1, 40.0, 96.6, 0.0};
  autonomy::Passage p;
  p.from = 0;
  p.to = 2;
  p.opening.centre_enu = {1.6, 2.8, 0.9};
  p.opening.normal_enu = {0.0, 1.0, 0.0};
  p.opening.width_axis_enu = {-1.0, 0.0, 0.0};
  p.opening.width_m = 0.59;
  p.opening.height_m = 0.81;
  p.through = {{{1.6, 1.05, 0.9}, 1.5708, 0.3}, {{1.6, 4.55, 0.9}, 1.5708, 0.3}};
  p.flown_s = 8.7;  // measured as a known passage: the way home is estimated from it
  c.passages.push_back(p);
  autonomy::Passage open;
  open.from = 2;
  open.to = 3;
  open.open = true;
  c.passages.push_back(open);
  c.walls_without_manhole = {{1, 3}, {3, 1}};
  // Compartment 1's GVI flight was cut by the battery: the rest of its path, resumed by the next sortie.
  c.gvi_flights = {1, 1, 1, 0};
  c.gvi_remainders.assign(4, {});
  mission::Waypoint a;
  a.position_enu_m = {1.2, 0.8, 1.1};
  a.yaw_rad = -0.75;
  a.yaw_mode = mission::YawMode::kFixed;
  a.max_speed_mps = 0.62;
  mission::Waypoint b = a;
  b.position_enu_m = {1.5, 0.9, 1.3};
  b.stop = true;
  b.dwell_s = 0.3;
  b.blend_tolerance_m = 0.08;
  c.gvi_remainders[1] = {a, b};
  c.gvi_predicted_s_per_m2 = 1.87;
  return c;
}

}  // namespace ballast::test
