// The GVI tour's flight model (tour_flight_time_s) against guidance itself, and the order refinement on it.
#include "mission/inspect/tour_flight.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "mission/guidance/path_follower.hpp"
#include "mission/inspect/gvi_planner.hpp"
#include "unit/inspect/gvi_test_util.hpp"

namespace ballast::mission {
namespace {

constexpr double kNoYaw = std::numeric_limits<double>::quiet_NaN();

// The GVI flights' guidance (autonomy::MissionConfig's gvi_corner_blend_m and gvi_corner_blend_tolerance_m).
GuidanceConfig gvi_guidance() {
  GuidanceConfig g;
  g.corner_blend_m = 0.3;
  g.corner_blend_tolerance_m = 0.04;
  return g;
}

struct Instance {
  std::vector<Eigen::Vector3d> positions;
  std::vector<double> yaws;
  tsp::RealCostMatrix distances;
  [[nodiscard]] TourNodes nodes() const { return TourNodes{positions, yaws, &distances}; }
};

// Node 0 the robot, then the points with their headings; straight-line distances.
Instance instance(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& yaws) {
  Instance in;
  in.positions = points;
  in.yaws = yaws;
  in.yaws[0] = kNoYaw;
  in.distances = tsp::RealCostMatrix(points.size(), 0.0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = 0; j < points.size(); ++j) in.distances(i, j) = (points[i] - points[j]).norm();
  }
  return in;
}

std::vector<tsp::Node> identity(std::size_t n) {
  std::vector<tsp::Node> order(n);
  std::iota(order.begin(), order.end(), 0);
  return order;
}

// Simulated seconds guidance takes to fly `path` with a vehicle that is always at the setpoint (100 Hz).
double guided_seconds(const GuidanceConfig& g, const Path& path, const Eigen::Vector3d& start, double start_yaw) {
  PathFollower follower(g);
  Pose pose;
  pose.position = start;
  pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(start_yaw, Eigen::Vector3d::UnitZ()));
  EXPECT_TRUE(follower.set_path(path, pose).ok());
  const TimeNs dt = kNsPerS / 100;
  TimeNs t = 0;
  while (!follower.finished() && t < 600 * kNsPerS) {
    const GuidanceSetpoint sp = follower.update(t, pose);
    pose.position = sp.position_enu_m;
    pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(sp.yaw_rad, Eigen::Vector3d::UnitZ()));
    t += dt;
  }
  EXPECT_TRUE(follower.finished());
  return ns_to_seconds(t);
}

TEST(TourFlight, AStraightRunIsOneTrapezoidAndAStopIsOneMore) {
  const TourFlightModel model{gvi_guidance(), 0.7, 0.25};
  // Five viewpoints 1 m apart on a line, one heading: a stop at the first (from the robot) and the last.
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 6; ++i) points.emplace_back(static_cast<double>(i), 0.0, 1.0);
  Instance in = instance(points, std::vector<double>(6, 0.0));
  // 1 m rest to rest at 1 m/s², 1 m/s: a triangle (2 s); then 4 m from rest to rest: 4 / 1 + 1 / 1 = 5 s.
  EXPECT_NEAR(tour_flight_time_s(model, in.nodes(), identity(6)), 2.0 + 5.0, 1e-9);
  // A heading 90° off at the third viewpoint: 1 m at 0.7 rad/s allows 0.446 m/s on both legs around it.
  in.yaws[3] = std::numbers::pi / 2;
  const double turned = tour_flight_time_s(model, in.nodes(), identity(6));
  EXPECT_GT(turned, 7.0 + 1.0);
  // Far too sharp a turn for a 1 m leg (3.1 rad at 0.7 rad/s needs 4.4 s): a stop that waits for the heading.
  in.yaws[3] = 3.1;
  EXPECT_GT(tour_flight_time_s(model, in.nodes(), identity(6)), turned);
}

TEST(TourFlight, PredictsGuidanceOnAPlannedTour) {
  GviConfig c = test::room_gvi_config();
  c.stop_at_viewpoints = false;
  c.yaw_rate_radps = 0.7;
  c.yaws_per_point = 4;
  c.viewpoint_dwell_s = 0.0;
  c.refine_order_passes = 20;
  c.order_guidance = gvi_guidance();
  map::VoxelMap m = test::make_map(test::room_config(0.1));
  test::paint_world(m, test::room_world());
  const map::CameraRays rays = test::coarse_camera();
  const map::Aabb room{{0.0, 0.0, 0.0}, {4.0, 4.0, 3.0}};
  const Eigen::Vector3d start(1.0, 1.0, 1.2);
  const auto fly = [&](const GviConfig& config, double* model_s) {
    auto planner = GviPlanner::create(m.grid(), room.size_m(), rays.directions_camera().size(), config);
    EXPECT_TRUE(planner.ok());
    auto plan = planner->plan(m, rays, test::all_but_floor(), room, start);
    EXPECT_TRUE(plan.ok()) << (plan.ok() ? "" : plan.error().message);
    EXPECT_GT(plan->visit_viewpoints.size(), 20U);
    if (model_s != nullptr) *model_s = plan->order.flight_model_s;
    // The robot's start heading: the first viewpoint's (the model does not price the first turn).
    const double guided_s =
        guided_seconds(config.order_guidance, plan->path, start, plan->path[plan->visit_waypoints[0]].yaw_rad);
    // The plan's own prediction is this replay (at 50 Hz, from the path's first waypoint's heading).
    EXPECT_NEAR(plan->stats.reference_flight_s, guided_s, 0.03 * guided_s);
    return guided_s;
  };
  double model_s = 0.0;
  const double refined_s = fly(c, &model_s);
  GviConfig tsp_only = c;
  tsp_only.refine_order_passes = 0;
  const double tsp_s = fly(tsp_only, nullptr);
  std::printf("[ tour ] model %.1f s, guided refined %.1f s, guided TSP order %.1f s\n", model_s, refined_s, tsp_s);
  // Guidance on the straight-pulled legs with a vehicle on its setpoint: the model within 15 %.
  EXPECT_NEAR(model_s, refined_s, 0.15 * refined_s) << "model " << model_s << " s, guided " << refined_s << " s";
  // And the refined order flies faster than the TSP's.
  EXPECT_LT(refined_s, tsp_s) << "refined " << refined_s << " s, TSP order " << tsp_s << " s";
}

TEST(TourFlight, RefinementStraightensAZigzagAndKeepsTheRobotFirst) {
  const TourFlightModel model{gvi_guidance(), 0.7, 0.25};
  // Viewpoints 0.5 m apart on a line, visited 2, 1, 4, 3, 6, 5 …: every corner a reversal.
  std::vector<Eigen::Vector3d> points{{-0.5, 0.0, 1.0}};
  for (int i = 0; i < 12; ++i) points.emplace_back(0.5 * i, 0.0, 1.0);
  const Instance in = instance(points, std::vector<double>(points.size(), 0.0));
  std::vector<tsp::Node> order{0};
  for (tsp::Node i = 1; i + 1 < static_cast<tsp::Node>(points.size()); i += 2) {
    order.push_back(i + 1);
    order.push_back(i);
  }
  const TourRefineStats stats = refine_tour(model, in.nodes(), order);
  EXPECT_EQ(order.front(), 0);
  std::vector<tsp::Node> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  EXPECT_EQ(sorted, identity(points.size()));  // a permutation: nothing lost or doubled
  EXPECT_EQ(order, identity(points.size()));   // straight along the line
  EXPECT_GT(stats.moves, 0);
  EXPECT_NEAR(stats.after_s, tour_flight_time_s(model, in.nodes(), order), 1e-9);
  EXPECT_LT(stats.after_s, 0.5 * stats.before_s);
}

TEST(TourFlight, RefinementNeverSlowsATourAndIsDeterministic) {
  const TourFlightModel model{gvi_guidance(), 0.7, 0.25};
  std::uint64_t state = 7;
  const auto next = [&state] {  // SplitMix64 in [0, 1)
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
  };
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<Eigen::Vector3d> points;
    std::vector<double> yaws;
    for (int i = 0; i < 40; ++i) {
      // A 0.35 m grid in a 3 × 3 × 2 m box, four headings: like GVI's viewpoints.
      points.emplace_back(0.35 * std::floor(next() * 9), 0.35 * std::floor(next() * 9), 0.35 * std::floor(next() * 6));
      yaws.push_back(0.5 * std::numbers::pi * std::floor(next() * 4));
    }
    const Instance in = instance(points, yaws);
    std::vector<tsp::Node> a = identity(points.size());
    std::vector<tsp::Node> b = a;
    const TourRefineStats sa = refine_tour(model, in.nodes(), a);
    const TourRefineStats sb = refine_tour(model, in.nodes(), b);
    EXPECT_EQ(a, b);
    EXPECT_EQ(a.front(), 0);
    EXPECT_LE(sa.after_s, sa.before_s);
    EXPECT_EQ(sa.after_s, sb.after_s);
    EXPECT_NEAR(sa.after_s, tour_flight_time_s(model, in.nodes(), a), 1e-9);
    EXPECT_LT(sa.after_s, sa.before_s) << "trial " << trial << ": a random order has something to gain";
  }
}

}  // namespace
}  // namespace ballast::mission
