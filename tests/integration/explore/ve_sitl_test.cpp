// VE in the lockstep simulator (DESIGN §1 mode 1, §5): the planner flies its own paths with guidance until the
// compartment is explored; repositioning through a large opening and homing along the global graph; the
// battery-aware homing trigger with a small battery.
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "integration/explore/ve_mission.hpp"
#include "mission/explore/path_ops.hpp"
#include "unit/explore/explore_scene.hpp"

namespace ballast::mission {
namespace {

using Eigen::Vector3d;
namespace ex = test::explore;

struct Rig {
  std::unique_ptr<sitl::Harness> h;
  map::LidarRays rays = ex::gain_rays();
  std::optional<VolumetricExplorer> explorer;
  std::optional<GlobalGraph> global;
};

/// A harness on `scenario` with the robot started at `start`, an explorer and an empty global graph.
void make(Rig& s, sim::Scenario scenario, const Vector3d& start, const VeConfig& config = {}) {
  scenario.mission.start_position_m = start;
  auto h = sitl::Harness::create(scenario, ex::fast_options());
  ASSERT_TRUE(h.ok()) << h.error().message;
  s.h = std::move(h).value();
  auto e = VolumetricExplorer::create(config, s.h->map(), s.h->robot_box(), s.rays, s.h->body_to_lidar());
  ASSERT_TRUE(e.ok()) << e.error().message;
  s.explorer.emplace(std::move(e).value());
  auto g = GlobalGraph::create({}, s.h->robot_box());
  ASSERT_TRUE(g.ok()) << g.error().message;
  s.global.emplace(std::move(g).value());
  s.h->hover(kNsPerS);  // the first scans
}

ex::VeLoop loop_for(Rig& s, const std::string& compartment, double max_height_m) {
  ex::VeLoop loop;
  loop.h = s.h.get();
  loop.explorer = &*s.explorer;
  loop.global = &*s.global;
  loop.prior = ex::prior_of(*s.h, compartment);
  loop.max_height_m = max_height_m;
  return loop;
}

std::vector<Vector3d> points_of(const Path& path) {
  std::vector<Vector3d> out;
  for (const Waypoint& w : path) out.push_back(w.position_enu_m);
  return out;
}

/// Every segment of a route is clear for the robot box with its margin (planner's check and the independent one),
/// except that the first may be clear only for the bare box: the robot may stand within its margin of a surface
/// after a tracking error, and the route then leaves along a segment free for the bare box.
bool route_clear(const map::VoxelMap& m, const map::RobotBox& robot, const std::vector<Vector3d>& poly) {
  if (poly.size() < 2) return false;
  map::RobotBox bare = robot;
  bare.margin_m = 0.0;
  const std::vector<Vector3d> first{poly[0], poly[1]};
  const std::vector<Vector3d> rest(poly.begin() + 1, poly.end());
  const bool first_ok = (polyline_free(m, robot, first) && ex::polyline_clear_by_sampling(m, robot, first)) ||
                        (polyline_free(m, bare, first) && ex::polyline_clear_by_sampling(m, bare, first));
  const bool rest_ok = polyline_free(m, robot, rest) && ex::polyline_clear_by_sampling(m, robot, rest);
  EXPECT_TRUE(first_ok) << "first segment";
  EXPECT_TRUE(rest_ok) << "later segments";
  return first_ok && rest_ok;
}

const sim::Compartment& compartment(const sitl::Harness& h, const std::string& id) {
  return h.scenario().compartments[*h.scenario().find(id)];
}

TEST(VeSitl, ExploresASim18CompartmentFromItsCentre) {
  Rig s;
  const sim::Scenario scenario = ex::load_scenario("sim18");
  const sim::Aabb interior = scenario.compartments[*scenario.find("K1")].interior;
  make(s, scenario, {interior.centre().x(), interior.centre().y(), 1.5});
  ex::VeLoop loop = loop_for(s, "K1", scenario.mission.max_flight_height_m);
  const TimeNs t0 = s.h->now_ns();
  loop.run();
  const double sim_s = static_cast<double>(s.h->now_ns() - t0) / kNsPerS;
  const ex::ObservableSet observable =
      ex::observable_voxels(*s.h, interior, scenario.mission.max_flight_height_m, s.h->robot_box().margin_m);
  const double share = ex::known_share(s.h->map(), observable.voxels);
  std::printf("sim18 K1: %d iterations, %.1f s simulated, %.2f m flown, %.4f of %zu observable voxels known\n",
              loop.iterations, sim_s, s.h->simulator().path_length_m(), share, observable.voxels.size());
  EXPECT_EQ(loop.last, VeStatus::kExplored) << to_string(loop.last) << " after " << loop.iterations;
  EXPECT_EQ(loop.worst_flight, sitl::FlightOutcome::kCompleted) << sitl::to_string(loop.worst_flight);
  EXPECT_EQ(s.h->collisions(), 0U);
  EXPECT_TRUE(loop.every_path_free_when_planned);
  EXPECT_LT(sim_s, 240.0);
  EXPECT_GT(observable.poses, 50U);
  EXPECT_GE(share, 0.99);
}

TEST(VeSitl, ExploresATallExp1CompartmentUnderAThreeMetreCap) {
  Rig s;
  const sim::Scenario scenario = ex::load_scenario("exp1");
  ASSERT_DOUBLE_EQ(scenario.mission.max_flight_height_m, 3.0);
  const sim::Aabb interior = scenario.compartments[*scenario.find("K1")].interior;
  ASSERT_NEAR(interior.size().z(), 5.0, 1e-9);
  make(s, scenario, {interior.centre().x(), interior.centre().y(), 1.5});
  ex::VeLoop loop = loop_for(s, "K1", 3.0);
  const TimeNs t0 = s.h->now_ns();
  loop.run();
  const double sim_s = static_cast<double>(s.h->now_ns() - t0) / kNsPerS;
  const ex::ObservableSet observable = ex::observable_voxels(*s.h, interior, 3.0, s.h->robot_box().margin_m);
  const double share = ex::known_share(s.h->map(), observable.voxels);
  std::printf(
      "exp1 K1: %d iterations, %.1f s simulated, highest waypoint %.2f m, %.4f of %zu observable voxels known\n",
      loop.iterations, sim_s, loop.max_waypoint_z_m, share, observable.voxels.size());
  EXPECT_EQ(loop.last, VeStatus::kExplored) << to_string(loop.last) << " after " << loop.iterations;
  EXPECT_EQ(loop.worst_flight, sitl::FlightOutcome::kCompleted) << sitl::to_string(loop.worst_flight);
  EXPECT_EQ(s.h->collisions(), 0U);
  EXPECT_LE(loop.max_waypoint_z_m, 3.0 + 1e-9);
  EXPECT_LT(sim_s, 300.0);
  EXPECT_GE(share, 0.99);
}

TEST(VeSitl, RepositionsThroughALargeOpeningAndHomesAlongTheGlobalGraph) {
  Rig s;
  const sim::Scenario scenario = ex::load_scenario("exp2");
  const sim::Aabb a = scenario.compartments[*scenario.find("K1")].interior;
  make(s, scenario, scenario.mission.start_position_m);
  const Vector3d home = s.h->pose().position;
  ex::VeLoop loop = loop_for(s, "K1", scenario.mission.max_flight_height_m);
  loop.max_iterations = 12;  // enough to have seen through the opening; A need not be finished
  loop.run();
  ASSERT_EQ(loop.worst_flight, sitl::FlightOutcome::kCompleted);
  ASSERT_GT(s.global->graph().size(), 4U);

  // A → B (K2, the neighbour along x through a 1.6 × 1.6 m opening).
  const map::Aabb b_prior = ex::prior_of(*s.h, "K2");
  const RouteStatus to_b = s.global->plan_to_box(s.h->map(), s.h->pose().position, b_prior, 3.0);
  ASSERT_EQ(to_b, RouteStatus::kOk) << to_string(to_b);
  const Path route = s.global->route();
  const std::vector<Vector3d> poly = points_of(route);
  // Never through unknown space: free by the planner's check and by the independent one.
  EXPECT_TRUE(route_clear(s.h->map(), s.h->robot_box(), poly));
  // Along the global graph: every waypoint between the robot and the target is a vertex of G_G.
  for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
    const VertexId v = s.global->graph().nearest(poly[i]);
    EXPECT_LT((s.global->graph().position(v) - poly[i]).norm(), 1e-9) << "waypoint " << i << " is not a vertex";
  }
  const sitl::FlightResult to_b_flight = s.h->fly(route, 60 * kNsPerS);
  EXPECT_EQ(to_b_flight.outcome, sitl::FlightOutcome::kCompleted) << sitl::to_string(to_b_flight.outcome);
  EXPECT_EQ(s.h->collisions(), 0U);
  const sim::Aabb b = compartment(*s.h, "K2").interior;
  EXPECT_TRUE(b.contains(s.h->pose().position)) << s.h->pose().position.transpose();
  EXPECT_FALSE(a.contains(s.h->pose().position));
  s.global->add_path(s.h->map(), route);

  // B → home (the start in A), along collision-free edges.
  ASSERT_EQ(s.global->plan_home(s.h->map(), s.h->pose().position), RouteStatus::kOk);
  const Path back = s.global->route();
  EXPECT_TRUE(route_clear(s.h->map(), s.h->robot_box(), points_of(back)));
  const sitl::FlightResult home_flight = s.h->fly(back, 60 * kNsPerS);
  EXPECT_EQ(home_flight.outcome, sitl::FlightOutcome::kCompleted) << sitl::to_string(home_flight.outcome);
  s.h->hover(kNsPerS);
  const double miss_m = (s.h->simulator().state().pose.position - home).norm();  // the true position
  std::printf("exp2: %zu G_G vertices, route to K2 %.2f m, home %.2f m, %.3f m from home\n", s.global->graph().size(),
              path_length_m(route), path_length_m(back), miss_m);
  EXPECT_LT(miss_m, 0.3);
  EXPECT_EQ(s.h->collisions(), 0U);
}

TEST(VeSitl, SmallBatteryRaisesReturnHomeInTimeToLandAboveReserve) {
  Rig s;
  // exp1's tall compartment takes VE ≈ 20 s; 250 mAh gives ≈ 32 s of hover, 25 s to the 20 % reserve.
  sim::Scenario scenario = ex::load_scenario("exp1");
  scenario.battery.capacity_mah = 250;
  const sim::Aabb interior = scenario.compartments[*scenario.find("K1")].interior;
  make(s, scenario, {interior.centre().x(), interior.centre().y(), 1.5});
  const double margin_s = 8.0;
  const double speed_mps = scenario.mission.nominal_speed_mps;
  const sim::BatteryModel& battery = s.h->simulator().battery();
  const double reserve = scenario.battery.reserve_fraction;
  auto endurance_s = [&] { return (battery.remaining_fraction() - reserve) * battery.hover_endurance_s(); };

  std::vector<HomingDecision> decisions;
  ex::VeLoop loop = loop_for(s, "K1", scenario.mission.max_flight_height_m);
  loop.before_iteration = [&] {
    if (s.global->graph().empty()) return true;
    const double home_m = s.global->distance_home_m(s.h->map(), s.h->pose().position);
    decisions.push_back(homing_check(home_m, speed_mps, endurance_s(), margin_s));
    return !decisions.back().return_now;
  };
  loop.run();
  ASSERT_GE(decisions.size(), 3U);
  const HomingDecision& fired = decisions.back();
  ASSERT_TRUE(fired.return_now) << "VE ended (" << to_string(loop.last) << ") before the trigger";
  // Every earlier cycle had the time to get home; this one is the first that does not.
  for (std::size_t i = 0; i + 1 < decisions.size(); ++i) EXPECT_FALSE(decisions[i].return_now) << "cycle " << i;
  EXPECT_LT(fired.time_available_s, fired.time_home_s);
  EXPECT_TRUE(std::isfinite(fired.time_home_s));
  // It fired late enough to have used the battery (not at once) ...
  EXPECT_LT(battery.remaining_fraction(), 0.6);
  // ... and early enough: home along G_G before the battery reaches its reserve.
  ASSERT_EQ(s.global->plan_home(s.h->map(), s.h->pose().position), RouteStatus::kOk);
  const sitl::FlightResult flight = s.h->fly(s.global->route(), 60 * kNsPerS);
  EXPECT_EQ(flight.outcome, sitl::FlightOutcome::kCompleted) << sitl::to_string(flight.outcome);
  const double miss_m = (s.h->simulator().state().pose.position - s.global->home()).norm();
  std::printf(
      "battery: fired after %zu cycles with %.1f s available for %.1f s home; arrived %.3f m from home "
      "with %.1f %% left (reserve %.0f %%)\n",
      decisions.size(), fired.time_available_s, fired.time_home_s, miss_m, 100.0 * battery.remaining_fraction(),
      100.0 * reserve);
  EXPECT_LT(miss_m, 0.3);
  EXPECT_GT(battery.remaining_fraction(), reserve);
  EXPECT_EQ(s.h->collisions(), 0U);
}

}  // namespace
}  // namespace ballast::mission
