#include "sim/ground_truth.hpp"

#include <cmath>
#include <fstream>
#include <numbers>

#include <Eigen/Geometry>

#include <gtest/gtest.h>

#include "sim_test_support.hpp"

namespace ballast::sim {
namespace {

struct World {
  explicit World(const std::string& text) : scenario(test::parse_or_die(text)) {
    auto g = build_world(scenario);
    EXPECT_TRUE(g.ok());
    geometry = std::move(g).value();
    auto r = RayScene::create(geometry);
    EXPECT_TRUE(r.ok());
    scene = std::move(r).value();
    collision = std::make_unique<CollisionWorld>(geometry);
    samples = SurfaceSamples::build(scenario, geometry, *collision);
  }
  Scenario scenario;
  WorldGeometry geometry;
  std::unique_ptr<RayScene> scene;
  std::unique_ptr<CollisionWorld> collision;
  SurfaceSamples samples;
};

TEST(SurfaceSamples, CoverTheInsideOfTheBoxAtTheKnownDensity) {
  World w(test::empty_box_yaml());
  // Inside faces only: 2·(4·3) + 2·(4·3) + 2·(3·3) = 66 m²; the outside of the hull is dropped. Faces
  // that are partly hidden (the slabs overlap at the joints) are resolved at the sample spacing.
  EXPECT_NEAR(w.samples.area_m2(Label::kPlate), 66.0, 66.0 * 0.03);
  EXPECT_NEAR(static_cast<double>(w.samples.size()), 66.0 * 100.0, 66.0 * 100.0 * 0.02);
  for (const SurfaceSample& s : w.samples.samples()) {
    const Eigen::Vector3d p = s.position_m.cast<double>();
    ASSERT_TRUE(Aabb({{0, 0, 0}, {4, 3, 3}}).contains(p, 1e-6));
    ASSERT_TRUE(Aabb({{0, 0, 0}, {4, 3, 3}}).contains(p + 0.01 * s.normal.cast<double>())) << "normals point inside";
    EXPECT_EQ(s.in_vc, !s.floor);  // default V_C: everything but the floor
  }
}

TEST(SurfaceSamples, HiddenInterfacesAreDropped) {
  // A profile standing on the floor: the strip of floor under it and its own bottom face are hidden.
  const std::string dense = "ground_truth: {sample_density_per_m2: 2500}\n";
  World bare(test::empty_box_yaml(dense));
  World with(test::empty_box_yaml(dense + "structure:\n  longitudinals: {spacing_m: 1.5, on_ceiling: false, "
                                          "on_side_walls: false, web_thickness_m: 0.1, flange_width_m: 0.2}\n"));
  const double floor_bare = [&] {
    double a = 0;
    for (const auto& s : bare.samples.samples()) a += s.floor ? static_cast<double>(s.area_m2) : 0.0;
    return a;
  }();
  double floor_with = 0;
  for (const auto& s : with.samples.samples()) floor_with += s.floor ? static_cast<double>(s.area_m2) : 0.0;
  // One longitudinal at y = 1.5, 4 m long, its web 0.1 m wide on the floor (2 cm samples: ±1 row).
  EXPECT_NEAR(floor_bare - floor_with, 4.0 * 0.1, 4.0 * 0.025);
  EXPECT_GT(with.samples.area_m2(Label::kLongitudinal), 4.0 * 2 * 0.2);
}

TEST(Inspectable, RespectsTheHeightCapAndDeltaMax) {
  std::string text = test::empty_box_yaml();
  text.replace(text.find("delta_max_m: 1.25"), 17, "delta_max_m: 1.25\n  max_flight_height_m: 1.0");
  text.replace(text.find("start_position_m: [2, 1.5, 1.5]"), 31, "start_position_m: [2, 1.5, 0.8]");
  World w(text);
  auto set = inspectable_set(w.scenario, w.geometry, w.samples, *w.scene, *w.collision, {});
  ASSERT_TRUE(set.ok()) << set.error().message;
  EXPECT_GT(set->candidate_poses, 100U);
  std::size_t wall_low = 0;
  std::size_t wall_low_inspectable = 0;
  const auto& samples = w.samples.samples();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const double z = static_cast<double>(samples[i].position_m.z());
    if (set->inspectable[i] != 0) {
      // No pose is above 1 m, so nothing above 1 m + δ_max can be seen within δ_max.
      EXPECT_LE(z, 1.0 + 1.25 + 1e-6);
    }
    if (std::abs(samples[i].normal.z()) < 0.5f && z > 0.5 && z < 1.5) {
      ++wall_low;
      wall_low_inspectable += set->inspectable[i];
    }
  }
  EXPECT_EQ(wall_low_inspectable, wall_low) << "the walls at flight height are all inspectable";
  const CoverageReport r = coverage_report(w.samples, set->inspectable, {});
  EXPECT_GT(r.inspectable_share(), 0.3);
  EXPECT_LT(r.inspectable_share(), 0.9);  // the ceiling (3 m up) is out of reach
  EXPECT_EQ(r.true_coverage(), 0.0);      // nothing flown yet
}

TEST(Inspectable, EveryWitnessHoldsTheTurnedBoxClearWithTheCameraOnItsMount) {
  World w(test::empty_box_yaml());
  Scenario sc = w.scenario;
  sc.vehicle.box_size_m = {0.5, 0.3, 0.24};  // oblong: a heading's box is not the one a quarter turn on
  const WitnessSearch search(sc, *w.scene, *w.collision);
  const CameraModel camera(sc.camera);
  const double clearance = sc.ground_truth.pose_clearance_m;
  const Eigen::Vector3d half = 0.5 * sc.vehicle.box_size_m;
  OrientedBox any_heading;  // the box at every heading: not clear near a wall, where only some headings fit
  any_heading.half_size = Eigen::Vector3d(half.head<2>().norm(), half.head<2>().norm(), half.z());
  std::size_t witnesses = 0;
  std::size_t turned_only = 0;  // witnesses at poses where some heading's box would touch
  const auto& samples = w.samples.samples();
  for (std::size_t i = 0; i < samples.size(); i += 37) {
    const SurfaceSample& s = samples[i];
    const Eigen::Vector3d q = (s.position_m + kSurfaceOffsetM * s.normal).cast<double>();
    search.for_each_witness(s, [&](const Witness& wit) {
      ++witnesses;
      EXPECT_TRUE(std::isfinite(wit.yaw_rad));
      const double steps = wit.yaw_rad / (sc.ground_truth.pose_yaw_step_deg * std::numbers::pi / 180.0);
      EXPECT_NEAR(steps, std::round(steps), 1e-9) << "a heading of the 15° set";
      const Eigen::Matrix3d r = Eigen::AngleAxisd(wit.yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      OrientedBox box;
      box.centre = wit.body_m;
      box.axes = r;
      box.half_size = half;
      EXPECT_GE(w.collision->nearest(box, clearance).distance_m, clearance) << wit.body_m.transpose();
      any_heading.centre = wit.body_m;
      if (w.collision->nearest(any_heading, clearance).distance_m < clearance) ++turned_only;
      // The camera as the simulator puts it (the body pose composed with the mount).
      Pose body;
      body.position = wit.body_m;
      body.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(wit.yaw_rad, Eigen::Vector3d::UnitZ()));
      const Pose cam = body.compose(camera.body_to_camera);
      EXPECT_LT((wit.camera_m - cam.position).norm(), 1e-9);
      const Eigen::Vector3d d = q - cam.position;
      EXPECT_LE(d.norm(), sc.mission.delta_max_m + 1e-9);
      EXPECT_TRUE(camera.in_frustum(cam.orientation.toRotationMatrix().transpose() * d));
      EXPECT_FALSE(w.scene->occluded(wit.camera_m.cast<float>(), d.normalized().cast<float>(),
                                     static_cast<float>(d.norm()) - 0.001f));
      return witnesses % 5 != 0;  // a few per sample
    });
  }
  EXPECT_GT(witnesses, 500U);
  EXPECT_GT(turned_only, 0U) << "some witnesses stand where only some headings fit";

  // The definition before session 13: the yaw free, the box axis-aligned, the camera at the body origin.
  World legacy(test::empty_box_yaml("ground_truth: {pose_yaw_step_deg: 0}\n"));
  const WitnessSearch old(legacy.scenario, *legacy.scene, *legacy.collision);
  std::size_t legacy_witnesses = 0;
  for (std::size_t i = 0; i < legacy.samples.size() && legacy_witnesses < 100; i += 37) {
    old.for_each_witness(legacy.samples.samples()[i], [&](const Witness& wit) {
      ++legacy_witnesses;
      EXPECT_TRUE(std::isnan(wit.yaw_rad));
      EXPECT_EQ(wit.camera_m, wit.body_m);
      return false;
    });
  }
  EXPECT_EQ(legacy_witnesses, 100U);
}

TEST(Inspectable, AYawStepBelowFiveDegreesIsRefused) {
  auto s = parse_scenario(test::empty_box_yaml("ground_truth: {pose_yaw_step_deg: 2}\n"), "test.yaml");
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("pose_yaw_step_deg"), std::string::npos) << s.error().message;
}

TEST(Inspectable, IsCachedByContentAndSurvivesACorruptCache) {
  ballast::test::TempDir dir("sim-cache");
  World w(test::two_rooms_yaml());
  auto first = inspectable_set(w.scenario, w.geometry, w.samples, *w.scene, *w.collision, dir.path());
  ASSERT_TRUE(first.ok()) << first.error().message;
  EXPECT_FALSE(first->from_cache);
  ASSERT_TRUE(std::filesystem::exists(first->cache_file));
  auto second = inspectable_set(w.scenario, w.geometry, w.samples, *w.scene, *w.collision, dir.path());
  ASSERT_TRUE(second.ok());
  EXPECT_TRUE(second->from_cache);
  EXPECT_EQ(first->inspectable, second->inspectable);
  // A different δ_max is a different key.
  Scenario other = w.scenario;
  other.mission.delta_max_m = 1.5;
  auto third = inspectable_set(other, w.geometry, w.samples, *w.scene, *w.collision, dir.path());
  ASSERT_TRUE(third.ok());
  EXPECT_FALSE(third->from_cache);
  EXPECT_NE(third->cache_file, first->cache_file);
  // A truncated file is ignored and rewritten, never trusted.
  std::filesystem::resize_file(first->cache_file, 20);
  auto fourth = inspectable_set(w.scenario, w.geometry, w.samples, *w.scene, *w.collision, dir.path());
  ASSERT_TRUE(fourth.ok());
  EXPECT_FALSE(fourth->from_cache);
  EXPECT_EQ(fourth->inspectable, first->inspectable);
}

TEST(CoverageTracker, OcclusionHidesWhatIsBehindStructure) {
  // A camera looking down the x axis at the east wall 1 m away, with and without a 1 × 1 m plate
  // (a two-sided mesh) half-way between.
  ballast::test::TempDir dir("sim-occl");
  const auto obj =
      dir.write("plate.obj", "v 3.5 1.0 1.0\nv 3.5 2.0 1.0\nv 3.5 2.0 2.0\nv 3.5 1.0 2.0\nf 1 2 3\nf 1 3 4\n");
  World open(test::empty_box_yaml());
  World blocked(test::empty_box_yaml("geometry:\n  meshes:\n    - {file: " + obj.string() + ", label: bracket}\n"));
  const Pose camera = Pose::from_position_yaw({3.0, 1.5, 1.5}, 0.0);
  CoverageTracker a(open.samples, *open.scene, open.scenario.camera, 1.25);
  CoverageTracker b(blocked.samples, *blocked.scene, blocked.scenario.camera, 1.25);
  EXPECT_GT(a.observe(camera), 0U);
  b.observe(camera);
  auto seen_on_wall = [](const SurfaceSamples& s, const CoverageTracker& t) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      n += std::isfinite(t.min_distance_m()[i]) && std::abs(s.samples()[i].position_m.x() - 4.0f) < 1e-4f;
    }
    return n;
  };
  EXPECT_GT(seen_on_wall(open.samples, a), 100U);
  EXPECT_EQ(seen_on_wall(blocked.samples, b), 0U) << "the 1 × 1 m plate hides the wall patch within δ_max";
  // Seeing it again from the same place adds nothing.
  EXPECT_EQ(a.observe(camera), 0U);
}

}  // namespace
}  // namespace ballast::sim
