// The mission's guidance on a route VE planned (issue 8): flown within the margin the planner kept around it.
#include <algorithm>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "autonomy/mission_runner.hpp"
#include "sim/scenario.hpp"
#include "sitl/harness.hpp"

namespace ballast::autonomy {
namespace {

using Eigen::Vector3d;

double distance_to_polyline(const Vector3d& p, const std::vector<Vector3d>& poly) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < poly.size(); ++i) {
    const Vector3d d = poly[i + 1] - poly[i];
    const double t = std::clamp((p - poly[i]).dot(d) / d.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (poly[i] + t * d - p).norm());
  }
  return best;
}

struct Flown {
  double farthest_m = 0.0;  ///< the true body's largest distance from the route's polyline
  sitl::FlightOutcome outcome = sitl::FlightOutcome::kRejected;
  std::size_t collisions = 0;
};

/// Flies `route` in sim18 from rest at its first point (yaw 0, as after the manhole into K15), with `guidance`
/// built from the harness's own.
Flown fly(const std::vector<Vector3d>& route, bool mission_guidance) {
  auto scenario = sim::load_scenario(sim::resolve_scenario("sim18"));
  EXPECT_TRUE(scenario.ok());
  scenario.value().mission.start_position_m = route.front();
  scenario.value().mission.start_yaw_rad = 0.0;
  sitl::HarnessOptions o;
  o.map_resolution_m = 0.1;
  o.simulator.inspectable = false;
  auto h = sitl::Harness::create(scenario.value(), o);
  EXPECT_TRUE(h.ok());
  sitl::Harness& harness = *h.value();
  if (mission_guidance) {
    EXPECT_TRUE(harness.set_guidance(flight_guidance(harness.guidance(), MissionConfig{})).ok());
  }
  harness.hover(kNsPerS / 2);
  Flown f;
  harness.set_tick_listener(
      [&](TimeNs, const Pose& p) { f.farthest_m = std::max(f.farthest_m, distance_to_polyline(p.position, route)); });
  mission::Path path;
  for (const Vector3d& p : route) path.push_back(mission::Waypoint{.position_enu_m = p});
  f.outcome = harness.fly(path, seconds_to_ns(20.0)).outcome;
  f.collisions = harness.collisions();
  return f;
}

// The route of the first VE path in sim18's K15 that, flown with sharp corners, touched a ceiling-high wall
// longitudinal in a session-9 run (its flight_failed event's route): a climbing 47° corner the vehicle ran
// 0.12 m past, more than the 0.075 m the planner's turning box kept across. The mission flies VE's paths on
// corner arcs (MissionConfig::corner_blend_m), with the arc's acceleration fed forward.
TEST(MissionGuidance, AClimbingCornerOfAVePathIsFlownWithinThePlannersMargin) {
  const std::vector<Vector3d> route{
      {9.774, 8.819, 1.014}, {9.354, 7.919, 1.655}, {9.179, 7.634, 1.970}, {9.076, 7.677, 2.272}};
  const Flown arcs = fly(route, true);
  EXPECT_EQ(arcs.outcome, sitl::FlightOutcome::kCompleted);
  EXPECT_EQ(arcs.collisions, 0U);
  EXPECT_LT(arcs.farthest_m, 0.075);
  // Why: guidance's sharp corners (the default GuidanceConfig) overshoot it by more than the margin.
  const Flown sharp = fly(route, false);
  EXPECT_GT(sharp.farthest_m, 0.1);
  EXPECT_GT(sharp.farthest_m, arcs.farthest_m + 0.03);
}

TEST(MissionRetries, AKnownManholeOnTheWayHomeIsTriedAgainWhileTheBatteryCoversTheWayHome) {
  MissionConfig c;
  c.known_manhole_first_time_attempts = 3;
  c.return_home_extra_attempts = 5;
  constexpr double kHalfReserve = 60.0;
  // The first three, always: on the way out or home, with the battery as low as it gets.
  for (std::uint32_t made = 0; made < 3; ++made) {
    EXPECT_TRUE(another_first_time_attempt(c, made, false, -100.0, kHalfReserve, 1e9));
    EXPECT_TRUE(another_first_time_attempt(c, made, true, -100.0, kHalfReserve, 1e9));
  }
  // On the way out, no more.
  EXPECT_FALSE(another_first_time_attempt(c, 3, false, 500.0, kHalfReserve, 10.0));
  // On the way home, five more while what is above half the reserve covers the way home.
  for (std::uint32_t made = 3; made < 8; ++made) {
    EXPECT_TRUE(another_first_time_attempt(c, made, true, 20.0, kHalfReserve, 80.0)) << made;  // 20 + 60 ≥ 80
    EXPECT_FALSE(another_first_time_attempt(c, made, true, 19.0, kHalfReserve, 80.0)) << made;
  }
  EXPECT_FALSE(another_first_time_attempt(c, 8, true, 500.0, kHalfReserve, 10.0)) << "five more, no more";
  // No route home, or no estimate: no more either.
  EXPECT_FALSE(another_first_time_attempt(c, 3, true, 500.0, kHalfReserve, std::numeric_limits<double>::infinity()));
  EXPECT_FALSE(another_first_time_attempt(c, 3, true, std::numeric_limits<double>::quiet_NaN(), kHalfReserve, 10.0));
  c.return_home_extra_attempts = 0;
  EXPECT_FALSE(another_first_time_attempt(c, 3, true, 500.0, kHalfReserve, 10.0));
}

}  // namespace
}  // namespace ballast::autonomy
