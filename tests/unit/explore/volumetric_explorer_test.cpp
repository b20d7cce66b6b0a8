// The VE iteration on box rooms: closed-loop exploration with exact synthetic scans (the robot "teleports" along
// each path, scanning every 0.5 m), the degenerate cases of the issue, determinism, the time budget and the
// allocation-free iteration.
#include "mission/explore/volumetric_explorer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "mission/explore/path_ops.hpp"
#include "support/alloc_counter.hpp"
#include "unit/explore/explore_scene.hpp"

namespace ballast::mission {
namespace {

using Eigen::Vector3d;
using test::explore::BoxWorld;

map::LidarRays gain_rays() {
  constexpr double kDeg = std::numbers::pi / 180.0;
  return map::LidarRays::uniform(-45.0 * kDeg, 45.0 * kDeg, 12, 36, 5.0).value();
}

struct RunResult {
  int iterations = 0;
  VeStatus last = VeStatus::kInvalidRequest;
  double initial_share = 0.0;  // after the scan at the start
  double known_share = 0.0;
  bool paths_clear = true;     // every path clear on the map it was planned on (independent check)
  bool paths_in_truth = true;  // every path clear of the true walls and obstacles
  double max_z_m = -1e9;       // highest waypoint
  double flown_m = 0.0;
};

/// True when the robot box (no margin) along the polyline stays inside the room and out of every obstacle.
bool clear_in_truth(const BoxWorld& world, const map::RobotBox& robot, const std::vector<Vector3d>& poly) {
  const Vector3d h = 0.5 * robot.size_m;
  auto ok = [&](const Vector3d& c) {
    if (((c - h).array() < world.room.min_m.array()).any() || ((c + h).array() > world.room.max_m.array()).any()) {
      return false;
    }
    for (const auto& o : world.obstacles) {
      if (((c - h).array() < o.max_m.array()).all() && ((c + h).array() > o.min_m.array()).all()) return false;
    }
    return true;
  };
  for (std::size_t i = 0; i < poly.size(); ++i) {
    if (i == 0) {
      if (!ok(poly[0])) return false;
      continue;
    }
    const Vector3d d = poly[i] - poly[i - 1];
    const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / 0.02)));
    for (int k = 1; k <= n; ++k) {
      if (!ok(poly[i - 1] + d * (static_cast<double>(k) / n))) return false;
    }
  }
  return true;
}

class ExploreRoom : public ::testing::Test {
 protected:
  void SetUp() override { robot_ = map::RobotBox{}; }

  VolumetricExplorer make_explorer(const VeConfig& config) {
    auto e = VolumetricExplorer::create(config, map_, robot_, rays_, scanner_.body_to_lidar);
    EXPECT_TRUE(e.ok()) << (e.ok() ? "" : e.error().message);
    return std::move(e).value();
  }

  /// Explores from `start` until "explored" or `max_iterations`, flying each path by teleporting and scanning every
  /// 0.5 m. `prior` is what the planner is told the compartment is.
  RunResult run(const map::Aabb& prior, const Vector3d& start, const VeConfig& config, int max_iterations = 40,
                double max_height_m = 1e9) {
    VolumetricExplorer explorer = make_explorer(config);
    RunResult r;
    Vector3d position = start;
    Vector3d direction = Vector3d::Zero();
    scanner_.scan(map_, world_, position);
    r.initial_share = test::explore::known_share(map_, test::explore::room_voxels(map_, world_));
    for (int it = 0; it < max_iterations; ++it) {
      VeRequest request;
      request.robot_pose_world = Pose::from_position_yaw(position, 0.0);
      request.compartment_world = prior;
      request.max_height_m = max_height_m;
      request.exploration_direction_world = direction;
      request.iteration = static_cast<std::uint64_t>(it);
      r.last = explorer.iterate(map_, request);
      ++r.iterations;
      if (r.last != VeStatus::kPath) break;
      std::vector<Vector3d> poly;
      for (const Waypoint& w : explorer.path()) poly.push_back(w.position_enu_m);
      r.paths_clear = r.paths_clear && test::explore::polyline_clear_by_sampling(map_, robot_, poly);
      r.paths_in_truth = r.paths_in_truth && clear_in_truth(world_, robot_, poly);
      for (const Vector3d& p : poly) r.max_z_m = std::max(r.max_z_m, p.z());
      r.flown_m += polyline_length_m(poly);
      // Fly: a scan every 0.5 m and at the end.
      for (std::size_t i = 1; i < poly.size(); ++i) {
        const Vector3d d = poly[i] - poly[i - 1];
        const int n = std::max(1, static_cast<int>(std::ceil(d.norm() / 0.5)));
        for (int k = 1; k <= n; ++k) scanner_.scan(map_, world_, poly[i - 1] + d * (static_cast<double>(k) / n));
      }
      direction = poly.back() - poly.front();
      position = poly.back();
    }
    r.known_share = test::explore::known_share(map_, test::explore::room_voxels(map_, world_));
    return r;
  }

  BoxWorld world_ = test::explore::pillar_room();
  map::VoxelMap map_ = test::make_map(test::explore::room_map_config(world_, 0.1));
  map::RobotBox robot_;
  map::LidarRays rays_ = gain_rays();
  test::explore::Scanner scanner_;
};

TEST_F(ExploreRoom, ExploresAPillarRoomToCompletion) {
  const RunResult r = run(world_.room, {1.0, 1.75, 1.2}, VeConfig{});
  EXPECT_EQ(r.last, VeStatus::kExplored) << "after " << r.iterations << " iterations";
  EXPECT_GE(r.known_share, 0.99);
  EXPECT_TRUE(r.paths_clear);
  EXPECT_TRUE(r.paths_in_truth);
  EXPECT_LT(r.initial_share, 0.95);  // the pillar's shadow and the blind cones need the robot to move
  EXPECT_GT(r.flown_m, 1.0);
  EXPECT_LE(r.iterations, 40);
}

TEST_F(ExploreRoom, ExploresWithAPriorOffByAMetre) {
  // The blueprint puts the compartment 1 m too far along x and 0.5 m along y: the robot starts outside the prior's
  // sampling box. VE still explores the real room.
  map::Aabb prior = world_.room;
  prior.min_m += Vector3d(1.0, 0.5, 0.0);
  prior.max_m += Vector3d(1.0, 0.5, 0.0);
  VeConfig config;
  config.gain_margin_m = 1.0;  // the margin the mission sets for a blueprint known to within a metre
  config.sampling_margin_m = 1.0;
  const RunResult r = run(prior, {0.6, 0.6, 1.2}, config);
  EXPECT_EQ(r.last, VeStatus::kExplored) << "after " << r.iterations << " iterations";
  EXPECT_GE(r.known_share, 0.99);
  EXPECT_TRUE(r.paths_clear);
  EXPECT_TRUE(r.paths_in_truth);
}

TEST_F(ExploreRoom, RespectsTheHeightCap) {
  const RunResult r = run(world_.room, {1.0, 1.75, 1.0}, VeConfig{}, 6, 1.5);
  EXPECT_GT(r.iterations, 1);
  EXPECT_LE(r.max_z_m, 1.5 + 1e-9);
}

TEST_F(ExploreRoom, ClearsTheRobotBoxWhenItStartsInUnknownSpace) {
  // One scan from the start leaves the LiDAR's blind cones (beyond ±45°) unknown, under the robot box too.
  const Vector3d start(1.0, 1.75, 1.2);
  scanner_.scan(map_, world_, start);
  ASSERT_EQ(map::box_collision(map_, start, robot_), map::CollisionStatus::kUnknown);
  std::size_t occupied_before = 0;
  for (map::VoxelIndex v = 0; v < map_.voxel_count(); ++v) {
    occupied_before += map_.occupancy(v) == map::Occupancy::kOccupied ? 1U : 0U;
  }
  VolumetricExplorer explorer = make_explorer(VeConfig{});
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw(start, 0.0);
  request.compartment_world = world_.room;
  EXPECT_EQ(explorer.iterate(map_, request), VeStatus::kPath);
  EXPECT_TRUE(explorer.stats().start_cleared);
  EXPECT_EQ(map::box_collision(map_, start, robot_), map::CollisionStatus::kFree);
  std::size_t occupied_after = 0;
  for (map::VoxelIndex v = 0; v < map_.voxel_count(); ++v) {
    occupied_after += map_.occupancy(v) == map::Occupancy::kOccupied ? 1U : 0U;
  }
  EXPECT_EQ(occupied_after, occupied_before);  // only unknown voxels were set free
  EXPECT_TRUE(explorer.path().front().position_enu_m.isApprox(start));
}

TEST_F(ExploreRoom, ReportsNoFeasibleSampleInAnUnknownMap) {
  VolumetricExplorer explorer = make_explorer(VeConfig{});
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw({1.0, 1.75, 1.2}, 0.0);
  request.compartment_world = world_.room;
  EXPECT_EQ(explorer.iterate(map_, request), VeStatus::kNoFeasibleSample);
  EXPECT_TRUE(explorer.stats().start_cleared);
  EXPECT_EQ(explorer.stats().vertices, 1U);
  // The only free voxels are the cleared start box: samples can only be drawn where a free box fits, around the
  // start, and every one is too close to it or blocked.
  EXPECT_LT(explorer.stats().draw_volume_m3, 0.01);
  EXPECT_EQ(explorer.stats().samples, VeConfig{}.max_samples);
  EXPECT_EQ(explorer.stats().rejected_sample_box + explorer.stats().rejected_near + explorer.stats().rejected_collision,
            explorer.stats().samples);
  EXPECT_TRUE(explorer.path().empty());
}

TEST_F(ExploreRoom, AFullyKnownRoomIsExploredWithEveryGainZero) {
  test::paint_world(map_, world_);
  VolumetricExplorer explorer = make_explorer(VeConfig{});
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw({1.0, 1.75, 1.2}, 0.0);
  request.compartment_world = world_.room;
  EXPECT_EQ(explorer.iterate(map_, request), VeStatus::kExplored);
  EXPECT_GT(explorer.stats().vertices, 100U);
  EXPECT_EQ(explorer.stats().max_vertex_gain_voxels, 0.0);
  EXPECT_TRUE(explorer.path().empty());
}

TEST_F(ExploreRoom, ARequestsOwnMinimumGainDecidesExplored) {
  // One scan from the start: the pillar's shadow is still unknown. The same map and samples (the same iteration
  // index) are judged against the request's Γ_VE,min when it gives one, against the config's otherwise.
  const Vector3d start(1.0, 1.75, 1.2);
  scanner_.scan(map_, world_, start);
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw(start, 0.0);
  request.compartment_world = world_.room;
  VolumetricExplorer by_config = make_explorer(VeConfig{});
  ASSERT_EQ(by_config.iterate(map_, request), VeStatus::kPath);
  const double r = map_.grid().resolution_m();
  const double largest_m3 = by_config.stats().max_vertex_gain_voxels * r * r * r;
  ASSERT_GT(largest_m3, VeConfig{}.min_gain_m3);
  request.min_gain_m3 = 1.000001 * largest_m3;
  EXPECT_EQ(by_config.iterate(map_, request), VeStatus::kExplored);
  request.min_gain_m3 = 0.5 * largest_m3;
  EXPECT_EQ(by_config.iterate(map_, request), VeStatus::kPath);
  VeConfig high;
  high.min_gain_m3 = 2.0 * largest_m3;
  VolumetricExplorer by_request = make_explorer(high);
  request.min_gain_m3 = -1.0;
  EXPECT_EQ(by_request.iterate(map_, request), VeStatus::kExplored);
  request.min_gain_m3 = 0.0;
  EXPECT_EQ(by_request.iterate(map_, request), VeStatus::kPath);
  request.min_gain_m3 = std::nan("");
  EXPECT_EQ(by_request.iterate(map_, request), VeStatus::kInvalidRequest);
  request.min_gain_m3 = std::numeric_limits<double>::infinity();
  EXPECT_EQ(by_request.iterate(map_, request), VeStatus::kInvalidRequest);
}

TEST_F(ExploreRoom, RefusesAStartInCollision) {
  test::paint_world(map_, world_);
  VolumetricExplorer explorer = make_explorer(VeConfig{});
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw({2.9, 1.7, 1.2}, 0.0);  // inside the pillar
  request.compartment_world = world_.room;
  EXPECT_EQ(explorer.iterate(map_, request), VeStatus::kStartInCollision);
  request.robot_pose_world.position = {std::nan(""), 0.0, 0.0};
  EXPECT_EQ(explorer.iterate(map_, request), VeStatus::kInvalidRequest);
}

TEST_F(ExploreRoom, GraphVerticesAndEdgesAreFreeAndBounded) {
  const Vector3d start(1.0, 1.75, 1.2);
  scanner_.scan(map_, world_, start);
  scanner_.scan(map_, world_, {2.0, 0.6, 1.5});
  VeConfig config;
  VolumetricExplorer explorer = make_explorer(config);
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw(start, 0.0);
  request.compartment_world = world_.room;
  ASSERT_EQ(explorer.iterate(map_, request), VeStatus::kPath);
  const Graph& g = explorer.graph();
  EXPECT_LE(g.size(), config.max_vertices);
  EXPECT_GT(g.size(), 50U);
  // Every 7th vertex and its edges, against the independent clearance check.
  for (std::size_t i = 0; i < g.size(); i += 7) {
    const auto v = static_cast<VertexId>(i);
    ASSERT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, {g.position(v)})) << "vertex " << i;
    for (const GraphEdge& e : g.edges(v)) {
      ASSERT_TRUE(test::explore::polyline_clear_by_sampling(map_, robot_, {g.position(v), g.position(e.to)}));
      EXPECT_LE(e.length_m, config.connection_radius_m + 1e-9);
    }
    EXPECT_TRUE(explorer.tree().reached(v));
    EXPECT_TRUE(explorer.sampling_box().contains(g.position(v)) || i == 0);
  }
  // The path ends where the best Λ_VE leads (or earlier, truncated) and is no longer than the maximum.
  EXPECT_LE(path_length_m(explorer.path()), config.max_path_length_m + 1e-9);
  EXPECT_TRUE(explorer.path().back().stop);
  // Yaw along the path: each waypoint faces the next one, the last keeps the heading of the last segment.
  const Path& path = explorer.path();
  ASSERT_GE(path.size(), 2U);
  for (std::size_t j = 0; j < path.size(); ++j) {
    EXPECT_EQ(path[j].yaw_mode, YawMode::kAlongPath);
    const Vector3d d =
        path[std::min(j + 1, path.size() - 1)].position_enu_m - path[j + 1 < path.size() ? j : j - 1].position_enu_m;
    EXPECT_NEAR(path[j].yaw_rad, std::atan2(d.y(), d.x()), 1e-12) << "waypoint " << j;
  }
  const auto scores = explorer.exploration_gains();
  for (const double s : scores) EXPECT_LE(s, explorer.stats().best_exploration_gain);
}

TEST_F(ExploreRoom, SameSeedAndIterationGiveTheSamePath) {
  const Vector3d start(1.0, 1.75, 1.2);
  scanner_.scan(map_, world_, start);
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw(start, 0.0);
  request.compartment_world = world_.room;
  request.exploration_direction_world = {1.0, 0.0, 0.0};
  VolumetricExplorer a = make_explorer(VeConfig{});
  VolumetricExplorer b = make_explorer(VeConfig{});
  ASSERT_EQ(a.iterate(map_, request), VeStatus::kPath);
  ASSERT_EQ(b.iterate(map_, request), VeStatus::kPath);
  ASSERT_EQ(a.path().size(), b.path().size());
  for (std::size_t i = 0; i < a.path().size(); ++i) {
    EXPECT_EQ(a.path()[i].position_enu_m, b.path()[i].position_enu_m);  // bit for bit
  }
  EXPECT_EQ(a.stats().vertices, b.stats().vertices);
  EXPECT_EQ(a.stats().best_exploration_gain, b.stats().best_exploration_gain);
  // Another iteration index draws other samples.
  request.iteration = 1;
  ASSERT_EQ(b.iterate(map_, request), VeStatus::kPath);
  EXPECT_NE(a.graph().position(1), b.graph().position(1));
}

TEST_F(ExploreRoom, ATimeBudgetThatIsNotHitChangesNothing) {
  const Vector3d start(1.0, 1.75, 1.2);
  scanner_.scan(map_, world_, start);
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw(start, 0.0);
  request.compartment_world = world_.room;
  VeConfig budgeted;
  budgeted.time_budget_ns = 60 * kNsPerS;
  VolumetricExplorer a = make_explorer(VeConfig{});
  VolumetricExplorer b = make_explorer(budgeted);
  ASSERT_EQ(a.iterate(map_, request), VeStatus::kPath);
  ASSERT_EQ(b.iterate(map_, request), VeStatus::kPath);
  EXPECT_FALSE(b.stats().budget_hit);
  ASSERT_EQ(a.path().size(), b.path().size());
  for (std::size_t i = 0; i < a.path().size(); ++i) EXPECT_EQ(a.path()[i].position_enu_m, b.path()[i].position_enu_m);
}

TEST_F(ExploreRoom, ATimeBudgetThatIsHitStopsSamplingEarly) {
  const Vector3d start(1.0, 1.75, 1.2);
  scanner_.scan(map_, world_, start);
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw(start, 0.0);
  request.compartment_world = world_.room;
  VeConfig config;
  TimeNs fake_now = 0;
  config.now_ns = [&fake_now] { return fake_now += kNsPerMs; };  // 1 ms per look at the clock
  config.time_budget_ns = 5 * kNsPerMs;
  VolumetricExplorer e = make_explorer(config);
  e.iterate(map_, request);
  EXPECT_TRUE(e.stats().budget_hit);
  EXPECT_LT(e.stats().samples, 32U * 8U);
}

TEST_F(ExploreRoom, AnIterationDoesNotAllocate) {
  const Vector3d start(1.0, 1.75, 1.2);
  scanner_.scan(map_, world_, start);
  VolumetricExplorer explorer = make_explorer(VeConfig{});
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw(start, 0.0);
  request.compartment_world = world_.room;
  ASSERT_EQ(explorer.iterate(map_, request), VeStatus::kPath);
  const test::AllocationWindow window;
  for (std::uint64_t k = 1; k <= 3; ++k) {
    request.iteration = k;
    EXPECT_EQ(explorer.iterate(map_, request), VeStatus::kPath);
  }
  EXPECT_EQ(window.allocations(), 0U);
}

TEST_F(ExploreRoom, VertexGainsAreTheMapsVolumeGainFromTheLidarMount) {
  // Γ_VE is the map's query (map::volume_gain) from the LiDAR at the vertex (level, yaw 0), counted in the prior
  // inflated by gain_margin_m; with clustering off, every vertex has its own.
  const Vector3d start(1.0, 1.75, 1.2);
  scanner_.scan(map_, world_, start);
  VeConfig config;
  config.gain_cluster_radius_m = 0.0;
  VolumetricExplorer explorer = make_explorer(config);
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw(start, 0.0);
  request.compartment_world = world_.room;
  ASSERT_EQ(explorer.iterate(map_, request), VeStatus::kPath);
  EXPECT_EQ(explorer.stats().gain_queries, explorer.graph().size());
  const map::IndexBox region = map_.grid().index_box_of(world_.room.inflated(config.gain_margin_m));
  EXPECT_EQ(explorer.gain_region().min, region.min);
  EXPECT_EQ(explorer.gain_region().max_exclusive, region.max_exclusive);
  map::VoxelSet set(map_.voxel_count(), config.max_gain_voxels);
  std::size_t positive = 0;
  for (std::size_t i = 0; i < explorer.graph().size(); i += 5) {
    const Vector3d& p = explorer.graph().position(static_cast<VertexId>(i));
    const Pose sensor = Pose{p, Eigen::Quaterniond::Identity()}.compose(scanner_.body_to_lidar);
    const std::size_t want = map::volume_gain(map_, rays_, sensor, set, &region);
    EXPECT_EQ(explorer.vertex_gains()[i], static_cast<double>(want)) << "vertex " << i;
    positive += want > 0 ? 1U : 0U;
  }
  EXPECT_GT(positive, 0U);
}

TEST_F(ExploreRoom, TheNotFreeTableGivesTheSameGraphAsTheMapsChecks) {
  // The table only makes the checks cheaper: with it and without it (max_table_entries = 0) the iteration draws the
  // same samples, keeps the same vertices and edges and returns the same path.
  const Vector3d start(1.0, 1.75, 1.2);
  scanner_.scan(map_, world_, start);
  scanner_.scan(map_, world_, {2.0, 0.6, 1.5});
  VeConfig without;
  without.max_table_entries = 0;
  VolumetricExplorer a = make_explorer(VeConfig{});
  VolumetricExplorer b = make_explorer(without);
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw(start, 0.0);
  request.compartment_world = world_.room;
  for (std::uint64_t it = 0; it < 3; ++it) {
    request.iteration = it;
    ASSERT_EQ(a.iterate(map_, request), VeStatus::kPath);
    ASSERT_EQ(b.iterate(map_, request), VeStatus::kPath);
    EXPECT_TRUE(a.stats().table_built);
    EXPECT_FALSE(b.stats().table_built);
    ASSERT_EQ(a.graph().size(), b.graph().size());
    EXPECT_EQ(a.stats().edges, b.stats().edges);
    EXPECT_EQ(a.stats().rejected_collision, b.stats().rejected_collision);
    for (std::size_t i = 0; i < a.graph().size(); ++i) {
      const auto v = static_cast<VertexId>(i);
      ASSERT_EQ(a.graph().position(v), b.graph().position(v)) << "vertex " << i;
      ASSERT_EQ(a.graph().degree(v), b.graph().degree(v)) << "vertex " << i;
    }
    ASSERT_EQ(a.path().size(), b.path().size());
    for (std::size_t i = 0; i < a.path().size(); ++i) EXPECT_EQ(a.path()[i].position_enu_m, b.path()[i].position_enu_m);
  }
}

TEST_F(ExploreRoom, ClusteredVerticesShareTheGainOfAnEvaluatedVertexWithinTheRadius) {
  // With gain_cluster_radius_m > 0 a vertex takes the gain of the first evaluated vertex (in id order) within the
  // radius; only vertices with none get their own query, and that query is the map's volume gain.
  const Vector3d start(1.0, 1.75, 1.2);
  scanner_.scan(map_, world_, start);
  const VeConfig config;  // 0.5 m clusters
  ASSERT_GT(config.gain_cluster_radius_m, 0.0);
  VolumetricExplorer explorer = make_explorer(config);
  VeRequest request;
  request.robot_pose_world = Pose::from_position_yaw(start, 0.0);
  request.compartment_world = world_.room;
  ASSERT_EQ(explorer.iterate(map_, request), VeStatus::kPath);
  const Graph& g = explorer.graph();
  std::vector<VertexId> reps;
  map::VoxelSet set(map_.voxel_count(), config.max_gain_voxels);
  const map::IndexBox region = explorer.gain_region();
  for (std::size_t i = 0; i < g.size(); ++i) {
    const Vector3d& p = g.position(static_cast<VertexId>(i));
    VertexId rep = kNoVertex;
    for (const VertexId r : reps) {
      if ((g.position(r) - p).norm() <= config.gain_cluster_radius_m) {
        rep = r;
        break;
      }
    }
    if (rep == kNoVertex) {
      reps.push_back(static_cast<VertexId>(i));
      const Pose sensor = Pose{p, Eigen::Quaterniond::Identity()}.compose(scanner_.body_to_lidar);
      EXPECT_EQ(explorer.vertex_gains()[i], static_cast<double>(map::volume_gain(map_, rays_, sensor, set, &region)));
    } else {
      EXPECT_EQ(explorer.vertex_gains()[i], explorer.vertex_gains()[static_cast<std::size_t>(rep)]) << "vertex " << i;
    }
  }
  EXPECT_EQ(explorer.stats().gain_queries, reps.size());
  EXPECT_LT(reps.size(), g.size() / 2);  // clustering saves most queries
}

TEST(VeConfig, ValidationNamesTheField) {
  EXPECT_TRUE(validate(VeConfig{}).ok());
  VeConfig c;
  c.min_edge_length_m = 2.0;
  ASSERT_FALSE(validate(c).ok());
  EXPECT_NE(validate(c).error().message.find("explore.min_edge_length_m"), std::string::npos);
  c = VeConfig{};
  c.zeta = -1.0;
  EXPECT_NE(validate(c).error().message.find("explore.zeta must be >= 0"), std::string::npos);
  c = VeConfig{};
  c.smoothing_cut_fraction = 0.7;
  EXPECT_NE(validate(c).error().message.find("smoothing_cut_fraction"), std::string::npos);
}

}  // namespace
}  // namespace ballast::mission
