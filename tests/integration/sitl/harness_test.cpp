// The lockstep SITL harness: simulator + rt executive (lockstep) + mapping and guidance tasks.
#include "sitl/harness.hpp"

#include <cstring>

#include <gtest/gtest.h>

#include "sim/scenario.hpp"

namespace ballast::sitl {
namespace {

sim::Scenario load(const std::string& name) {
  auto scenario = sim::load_scenario(sim::resolve_scenario(name));
  EXPECT_TRUE(scenario.ok()) << (scenario.ok() ? "" : scenario.error().message);
  return scenario.value();
}

HarnessOptions fast_options() {
  HarnessOptions o;
  o.map_resolution_m = 0.1;
  o.simulator.inspectable = false;
  return o;
}

std::uint64_t fnv(const void* data, std::size_t n, std::uint64_t h = 1469598103934665603ULL) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

std::size_t count(const map::VoxelMap& m, map::Occupancy o) {
  std::size_t n = 0;
  for (map::VoxelIndex v = 0; v < m.voxel_count(); ++v) n += m.occupancy(v) == o ? 1 : 0;
  return n;
}

TEST(Harness, HoveringMapsTheStartCompartment) {
  auto h = Harness::create(load("sim18"), fast_options());
  ASSERT_TRUE(h.ok()) << h.error().message;
  (*h)->hover(seconds_to_ns(1.05));
  EXPECT_GE((*h)->scans_integrated(), 9U);
  EXPECT_EQ((*h)->scans_dropped(), 0U);
  EXPECT_GE((*h)->camera_frames_integrated(), 9U);
  EXPECT_EQ((*h)->collisions(), 0U);
  // The walls around the start are occupied, the space around the robot free.
  EXPECT_GT(count((*h)->map(), map::Occupancy::kOccupied), 2000U);
  const Eigen::Vector3d start = (*h)->pose().position;
  EXPECT_EQ((*h)->map().occupancy_at(start + Eigen::Vector3d(0.5, 0, 0)), map::Occupancy::kFree);
  // The mapping and guidance tasks ran at their rates in virtual time.
  const auto& exec = (*h)->executive();
  EXPECT_EQ(exec.task_stats(*exec.find_task("guidance")).runs, 52U);
  EXPECT_EQ(exec.task_stats(*exec.find_task("mapping")).runs, 21U);
}

TEST(Harness, FliesAPathInsideACompartmentWithoutCollision) {
  auto h = Harness::create(load("sim18"), fast_options());
  ASSERT_TRUE(h.ok()) << h.error().message;
  (*h)->hover(seconds_to_ns(0.5));
  const Eigen::Vector3d s = (*h)->pose().position;
  const mission::Path square{
      {s + Eigen::Vector3d(0.8, 0, 0)}, {s + Eigen::Vector3d(0.8, 0.8, 0)}, {s + Eigen::Vector3d(0, 0.8, 0)}, {s}};
  const FlightResult r = (*h)->fly(square, seconds_to_ns(30));
  EXPECT_EQ(r.outcome, FlightOutcome::kCompleted) << to_string(r.outcome);
  EXPECT_LT(r.max_tracking_error_m, 0.2);
  EXPECT_EQ((*h)->collisions(), 0U);
  EXPECT_LT(((*h)->pose().position - s).norm(), 0.2);
  // The square is 4 × 0.8 m (path_length_m counts from its first waypoint: add the first leg).
  EXPECT_NEAR((*h)->simulator().path_length_m(), 0.8 + mission::path_length_m(square), 0.4);
}

TEST(Harness, AFlightIntoAWallStopsAtTheCollision) {
  auto h = Harness::create(load("sim18"), fast_options());
  ASSERT_TRUE(h.ok()) << h.error().message;
  const Eigen::Vector3d s = (*h)->pose().position;
  const mission::Path into_wall{{s + Eigen::Vector3d(0, 30, 0)}};  // far beyond the compartment
  const FlightResult r = (*h)->fly(into_wall, seconds_to_ns(40));
  EXPECT_EQ(r.outcome, FlightOutcome::kCollision) << to_string(r.outcome);
  EXPECT_GE((*h)->collisions(), 1U);
}

TEST(Harness, SameScenarioAndCallsGiveTheSameTrajectoryAndMap) {
  auto run = [] {
    auto h = Harness::create(load("sim18"), fast_options());
    EXPECT_TRUE(h.ok());
    (*h)->hover(seconds_to_ns(0.3));
    const Eigen::Vector3d s = (*h)->pose().position;
    const mission::Path path{{s + Eigen::Vector3d(1.0, 0.5, 0.3)}};
    (*h)->fly(path, seconds_to_ns(10));
    const Pose p = (*h)->pose();
    std::uint64_t d = fnv(p.position.data(), sizeof(double) * 3);
    d = fnv(p.orientation.coeffs().data(), sizeof(double) * 4, d);
    const auto states = (*h)->map().state_bytes();
    return fnv(states.data(), states.size(), d);
  };
  EXPECT_EQ(run(), run());
}

}  // namespace
}  // namespace ballast::sitl
