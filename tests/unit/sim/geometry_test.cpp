#include "sim/geometry.hpp"

#include <map>
#include <utility>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "sim/ray_scene.hpp"
#include "sim/rng.hpp"
#include "sim_test_support.hpp"

namespace ballast::sim {
namespace {

using ::testing::HasSubstr;

// sim18 is built once for the suite (it is the world every other test of the mission flies in).
class Sim18World : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto s = load_scenario(resolve_scenario("sim18"));
    ASSERT_TRUE(s.ok()) << s.error().message;
    scenario_ = new Scenario(std::move(s).value());
    auto g = build_world(*scenario_);
    ASSERT_TRUE(g.ok()) << g.error().message;
    geometry_ = new WorldGeometry(std::move(g).value());
    auto r = RayScene::create(*geometry_);
    ASSERT_TRUE(r.ok()) << r.error().message;
    scene_ = std::move(r).value().release();
  }
  static void TearDownTestSuite() {
    delete scene_;
    delete geometry_;
    delete scenario_;
  }
  static float first_hit(const Eigen::Vector3d& from, const Eigen::Vector3d& dir, double max_m) {
    return scene_->cast(from.cast<float>(), dir.normalized().cast<float>(), static_cast<float>(max_m)).distance_m;
  }
  static Scenario* scenario_;
  static WorldGeometry* geometry_;
  static RayScene* scene_;
};
Scenario* Sim18World::scenario_ = nullptr;
WorldGeometry* Sim18World::geometry_ = nullptr;
RayScene* Sim18World::scene_ = nullptr;

TEST_F(Sim18World, EveryPieceIsClosedAndWoundOutward) {
  std::size_t closed = 0;
  for (const Piece& p : geometry_->pieces()) {
    if (p.kind == PieceKind::kTriangle) continue;
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (std::uint32_t v = 0; v < p.vertex_count; ++v) centroid += geometry_->vertices()[p.first_vertex + v];
    centroid /= p.vertex_count;
    for (std::uint32_t f = p.first_face; f < p.first_face + p.face_count; ++f) {
      const Face& face = geometry_->faces()[f];
      for (std::uint8_t k = 0; k < face.count; ++k) ++directed[{face.v[k], face.v[(k + 1) % face.count]}];
      ASSERT_GT(face.normal.dot(geometry_->vertices()[face.v[0]] - centroid), 0.0) << "inward face";
    }
    for (const auto& [edge, count] : directed) {
      ASSERT_EQ(count, 1) << "edge used twice in one direction";
      ASSERT_EQ(directed.count({edge.second, edge.first}), 1U) << "edge without its twin: the piece is open";
    }
    ++closed;
  }
  EXPECT_GT(closed, 1000U);
}

TEST_F(Sim18World, NoRayEscapesFromAnyCompartment) {
  Rng rng(5);
  const double diagonal = geometry_->bounds().size().norm();
  for (const Compartment& c : scenario_->compartments) {
    const Eigen::Vector3d from = c.interior.centre();
    // Random directions, plus every interior corner and edge midpoint (the joints between slabs).
    std::vector<Eigen::Vector3d> dirs;
    for (int i = 0; i < 400; ++i) dirs.emplace_back(rng.normal(), rng.normal(), rng.normal());
    for (int i = 0; i < 27; ++i) {
      const Eigen::Vector3d f((i % 3) * 0.5, ((i / 3) % 3) * 0.5, (i / 9) * 0.5);
      const Eigen::Vector3d target = c.interior.min + f.cwiseProduct(c.interior.size());
      if ((target - from).norm() > 1e-9) dirs.push_back(target - from);
    }
    for (const Eigen::Vector3d& d : dirs) {
      const float hit = first_hit(from, d, diagonal);
      ASSERT_TRUE(std::isfinite(hit)) << c.id << " ray " << d.transpose() << " escaped the tank";
    }
  }
}

TEST_F(Sim18World, ManholesAreRealHolesWithRoundedCorners) {
  for (const Opening& o : scenario_->openings) {
    const Eigen::Vector3d n = o.normal_a_to_b();
    const int u = 1 - o.axis;
    Eigen::Vector3d du = Eigen::Vector3d::Zero();
    du[u] = 1.0;
    const Eigen::Vector3d dz = Eigen::Vector3d::UnitZ();
    const double face_distance = 0.5;
    auto probe = [&](const Eigen::Vector3d& at) {  // from 0.5 m in front of the wall, along the normal
      Eigen::Vector3d from = at;
      from[o.axis] = o.wall_min_m - face_distance;
      return first_hit(from, n, 1.5);
    };
    const double hw = 0.5 * o.width_m;
    const double hh = 0.5 * o.height_m;
    EXPECT_FALSE(std::isfinite(probe(o.centre_m))) << "the centre of the manhole must be open";
    for (const auto& [axis, half] : {std::pair{du, hw}, std::pair{dz, hh}}) {
      for (double sign : {-1.0, 1.0}) {
        // 5 cm inside the rim: open; 5 cm outside it: the wall, 0.5 m ahead.
        EXPECT_FALSE(std::isfinite(probe(o.centre_m + sign * (half - 0.05) * axis)));
        EXPECT_NEAR(probe(o.centre_m + sign * (half + 0.05) * axis), face_distance, 1e-3);
      }
    }
    // Corners: 2 cm in from both edges lies in the fillet (material); the fillet's centre is open.
    const double r = o.corner_radius_m;
    for (double su : {-1.0, 1.0}) {
      for (double sz : {-1.0, 1.0}) {
        const Eigen::Vector3d corner = o.centre_m + su * hw * du + sz * hh * dz;
        EXPECT_NEAR(probe(corner - 0.02 * (su * du + sz * dz)), face_distance, 1e-3);
        EXPECT_FALSE(std::isfinite(probe(corner - r * (su * du + sz * dz))));
      }
    }
  }
}

TEST_F(Sim18World, StructureHasEveryLabelAndKeepsTheAccessPathsClear) {
  std::array<std::size_t, kLabelCount> count{};
  for (const Piece& p : geometry_->pieces()) ++count[static_cast<std::size_t>(p.label)];
  for (std::size_t l = 0; l < kLabelCount; ++l) EXPECT_GT(count[l], 0U) << label_name(static_cast<Label>(l));
  for (const Opening& o : scenario_->openings) {
    Aabb path = o.hole_box();
    path.min[o.axis] -= 0.9;
    path.max[o.axis] += 0.9;
    for (const Piece& p : geometry_->pieces()) {
      if (p.label == Label::kPlate) continue;
      ASSERT_FALSE(p.bounds.overlaps(path)) << label_name(p.label) << " in front of a manhole";
    }
  }
}

TEST(Geometry, SubtractBoxCoversTheDifferenceExactly) {
  Rng rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    auto random_box = [&] {
      Eigen::Vector3d a(rng.uniform(0, 2), rng.uniform(0, 2), rng.uniform(0, 2));
      Eigen::Vector3d b(rng.uniform(0, 2), rng.uniform(0, 2), rng.uniform(0, 2));
      return Aabb{a.cwiseMin(b), a.cwiseMax(b)};
    };
    const Aabb box = random_box();
    const Aabb cut = random_box();
    const auto parts = subtract_box(box, cut);
    const Aabb inter{box.min.cwiseMax(cut.min), box.max.cwiseMin(cut.max)};
    const double expected = box.volume() - (box.overlaps(cut) ? inter.volume() : 0.0);
    double sum = 0;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      sum += parts[i].volume();
      EXPECT_FALSE(parts[i].overlaps(cut, 1e-12));
      EXPECT_TRUE(box.contains(parts[i].min, 1e-12) && box.contains(parts[i].max, 1e-12));
      for (std::size_t j = 0; j < i; ++j) EXPECT_FALSE(parts[i].overlaps(parts[j], 1e-12));
    }
    EXPECT_NEAR(sum, expected, 1e-9);
  }
}

TEST(Geometry, MeshFileAddsLabelledTriangles) {
  ballast::test::TempDir dir("sim-mesh");
  // A 0.4 m cube standing on the floor of the empty box.
  const auto obj = dir.write("anode.obj",
                             "v 1.8 1.3 0\nv 2.2 1.3 0\nv 2.2 1.7 0\nv 1.8 1.7 0\n"
                             "v 1.8 1.3 0.4\nv 2.2 1.3 0.4\nv 2.2 1.7 0.4\nv 1.8 1.7 0.4\n"
                             "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
                             "f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
  const Scenario s = test::parse_or_die(
      test::empty_box_yaml("geometry:\n  meshes:\n    - {file: " + obj.string() + ", label: anode}\n"));
  auto g = build_world(s);
  ASSERT_TRUE(g.ok()) << g.error().message;
  std::size_t mesh_triangles = 0;
  for (const Piece& p : g->pieces()) mesh_triangles += p.kind == PieceKind::kTriangle && p.label == Label::kAnode;
  EXPECT_EQ(mesh_triangles, 12U);
  auto scene = RayScene::create(*g);
  ASSERT_TRUE(scene.ok());
  const RayScene::Hit hit = (*scene)->cast({2.0f, 1.5f, 1.5f}, {0.0f, 0.0f, -1.0f}, 5.0f);
  ASSERT_TRUE(hit.hit());
  EXPECT_NEAR(hit.distance_m, 1.1f, 1e-4f);  // the cube's top at 0.4 m, not the floor
  EXPECT_EQ(g->triangle_label(hit.triangle), Label::kAnode);

  const auto bad = dir.write("broken.obj", "this is not a mesh\n");
  const Scenario sb =
      test::parse_or_die(test::empty_box_yaml("geometry:\n  meshes:\n    - {file: " + bad.string() + "}\n"));
  auto gb = build_world(sb);
  ASSERT_FALSE(gb.ok());
  EXPECT_THAT(gb.error().message, HasSubstr(bad.string()));
}

TEST(Geometry, SameScenarioGivesTheSameWorldAndTheSeedChangesIt) {
  const std::string text = test::two_rooms_yaml("structure:\n  anodes: {per_compartment: 3}\n");
  const Scenario a = test::parse_or_die(text);
  Scenario b = a;
  auto ga = build_world(a);
  auto gb = build_world(b);
  ASSERT_TRUE(ga.ok() && gb.ok());
  EXPECT_EQ(ga->hash(), gb->hash());
  b.seed = 4;
  auto gc = build_world(b);
  ASSERT_TRUE(gc.ok());
  EXPECT_NE(ga->hash(), gc->hash());  // the anodes move with the seed
}

}  // namespace
}  // namespace ballast::sim
