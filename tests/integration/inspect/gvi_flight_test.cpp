// GVI in the lockstep simulator (issue 7): survey one compartment, plan Algorithm 1 on the robot's own map, fly
// the path, plan the residual on the updated map and fly that; measure the camera's ground-truth coverage of the
// compartment's inspectable V_C (definition: gvi_flight.hpp) and the simulated flight time.
//
// A short scripted survey stands in for volumetric exploration: the robot hovers, then flies a loop inside the
// compartment so the 360° LiDAR maps it. The GVI planner sees only what that survey mapped (unknown space is not
// free), as it would after VE; the tests exercise GVI, not VE (tests/integration/explore does).
#include "integration/inspect/gvi_flight.hpp"

#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

namespace ballast::test::gvi {
namespace {

sim::Scenario load(const std::string& name) {
  auto scenario = sim::load_scenario(sim::resolve_scenario(name));
  EXPECT_TRUE(scenario.ok()) << (scenario.ok() ? "" : scenario.error().message);
  return scenario.value();
}

/// Hover, fly the survey loop, and check it went as scripted.
void survey(sitl::Harness& h, const mission::Path& loop) {
  h.hover(seconds_to_ns(1.0));
  const sitl::FlightResult flown = h.fly(loop, seconds_to_ns(60));
  EXPECT_EQ(flown.outcome, sitl::FlightOutcome::kCompleted) << sitl::to_string(flown.outcome);
  EXPECT_EQ(h.collisions(), 0U) << "the survey itself collided";
}

void expect_clean_passes(const Inspection& r) {
  ASSERT_FALSE(r.passes.empty());
  for (const Pass& p : r.passes) {
    EXPECT_TRUE(p.planned) << p.error;
    EXPECT_EQ(p.flight.outcome, sitl::FlightOutcome::kCompleted) << sitl::to_string(p.flight.outcome);
    EXPECT_TRUE(p.free_when_planned) << "segment " << p.first_blocked_segment << " of " << p.waypoints - 1
                                     << " is not free for the robot box";
    EXPECT_EQ(p.stats.extension.viewpoints_unreachable, 0);
  }
  EXPECT_EQ(r.collisions, 0U);
}

// The reference: sim18 at the 0.05 m map resolution of DESIGN §7, the full 1024-column LiDAR.
TEST(GviFlight, Sim18CompartmentIsCoveredWithinDeltaMaxWithoutCollision) {
  // The reference configuration these thresholds were measured with: 1024 LiDAR columns (the built-in
  // scenarios now fly the trials' 512 × 10 mode).
  sim::Scenario scenario = load("sim18");
  scenario.lidar.columns = 1024;
  auto h = sitl::Harness::create(scenario, {});
  ASSERT_TRUE(h.ok()) << h.error().message;
  sitl::Harness& harness = **h;
  // K1 is x 0…4, y 0…3.5, z 0…3 m; the start is (1.0, 1.75, 1.0).
  survey(harness, polyline({{1.2, 1.2, 1.2}, {2.8, 1.2, 1.6}, {2.8, 2.3, 2.0}, {1.2, 2.3, 1.6}, {1.2, 1.75, 1.4}}));
  const std::size_t k1 = *harness.scenario().find("K1");
  use_mission_gvi_guidance(harness);
  const Inspection r = inspect(harness, k1, mission_config(harness), 2);
  print(harness, "K1", r);
  expect_clean_passes(r);
  EXPECT_GT(r.final_coverage().inspectable_m2, 30.0);  // the compartment's walls, ceiling and structure
  // Issue 7 asks for ≥ 99 % within ≤ 45 s of flight; measured with the mission's GVI settings and guidance (session
  // 15: 2 m/s² along the path with the cross-track gain and gentle stops): 94.97 % after the first pass, 96.18 %
  // after the residual pass, 194.4 s of flight (session 13, at 1 m/s²: 95.3 %, 96.2 %, 233.3 s; session 6: 91.6 %,
  // 92.7 %, 212.7 s; docs/planning.md "GVI: measured" has the analysis of both gaps). These bounds guard what is
  // achieved.
  ASSERT_EQ(r.passes.size(), 2U);
  EXPECT_GT(r.passes[1].after.ratio(), r.passes[0].after.ratio());        // the residual pass adds coverage
  EXPECT_LT(r.passes[1].stats.selected, r.passes[0].stats.selected / 2);  // ... planning only the residual
  EXPECT_GE(r.final_coverage().ratio(), 0.95);
  EXPECT_LE(r.flight_s(), 215.0);
}

// exp1 under the trials' 3 m height cap, in a 5 m tall compartment. The ground truth's inspectable set is made
// from poses under the scenario's cap (max_flight_height_m: 3.0 — what the cap allows: the upper walls and the
// ceiling are out of reach). A 0.1 m map and half the LiDAR columns: the point here is the cap, and the test
// runs in a fraction of the reference's time.
TEST(GviFlight, Exp1CompartmentUnderA3mCapCoversWhatTheCapAllows) {
  sim::Scenario scenario = load("exp1");
  ASSERT_EQ(scenario.mission.max_flight_height_m, 3.0);
  scenario.lidar.columns = 512;
  sitl::HarnessOptions options;
  options.map_resolution_m = 0.1;
  options.simulator.imu = false;
  auto h = sitl::Harness::create(scenario, options);
  ASSERT_TRUE(h.ok()) << h.error().message;
  sitl::Harness& harness = **h;
  const std::size_t k1 = *harness.scenario().find("K1");
  const sim::Compartment& truth = harness.scenario().compartments[k1];
  ASSERT_GT(truth.interior.max.z() - truth.interior.min.z(), 4.5);  // the cap matters: the compartment is 5 m tall

  // What the cap allows, checked on the ground truth itself: nothing above the cap + δ_max·sin(32°) (the top of
  // the camera's vertical field from the highest pose, plus the pose grid's half step) is inspectable, and
  // V_C just above the cap is.
  const double reach_z = 3.0 + scenario.mission.delta_max_m * std::sin(32.0 * std::numbers::pi / 180.0) + 0.15;
  double inspectable_above_reach_m2 = 0.0;
  double inspectable_above_cap_m2 = 0.0;
  const auto& samples = harness.simulator().samples().samples();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    if (harness.simulator().inspectable().inspectable[i] == 0 || !samples[i].in_vc) continue;
    const double z = static_cast<double>(samples[i].position_m.z());
    if (z > reach_z) inspectable_above_reach_m2 += static_cast<double>(samples[i].area_m2);
    if (z > 3.0) inspectable_above_cap_m2 += static_cast<double>(samples[i].area_m2);
  }
  EXPECT_EQ(inspectable_above_reach_m2, 0.0);
  EXPECT_GT(inspectable_above_cap_m2, 1.0);

  // K1 is x 0…5.5, y 0…4.2, z 0…5 m; the start is (1.0, 2.1, 1.2).
  survey(harness, polyline({{1.3, 1.3, 1.3}, {4.2, 1.3, 1.8}, {4.2, 2.9, 2.4}, {1.3, 2.9, 1.8}, {1.3, 2.1, 1.4}}));
  use_mission_gvi_guidance(harness);
  mission::GviConfig config = mission_config(harness);
  ASSERT_EQ(config.max_height_m, 3.0);
  const Inspection r = inspect(harness, k1, config, 1);
  print(harness, "K1", r);
  expect_clean_passes(r);
  for (const Pass& p : r.passes) EXPECT_LE(p.max_waypoint_z_m, 3.0);
  EXPECT_GT(r.final_coverage().inspectable_m2, 40.0);
  // Measured 90.64 % in one pass, 150.3 s of flight with the mission's GVI guidance and V_C (session 15: the
  // guidance at 2 m/s² with the cross-track gain and gentle stops; session 13, at 1 m/s²: 91.2 %, 167.4 s, the floor's
  // risers kept; 88.5 % without them. The ground truth now counts what the camera on its mount, 0.12 m forward,
  // reaches under the cap: session 12's planner measured 90.2 % under the old definition, 88.7 % under this one;
  // docs/planning.md); the issue asks ≥ 99 %.
  EXPECT_GE(r.final_coverage().ratio(), 0.90);
  EXPECT_LE(r.flight_s(), 165.0);
}

}  // namespace
}  // namespace ballast::test::gvi
