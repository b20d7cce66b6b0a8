#include "mission/map/octomap_io.hpp"

#include <random>
#include <sstream>

#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <gtest/gtest.h>

#include "unit/map/map_test_util.hpp"

namespace ballast::map {
namespace {

using test::compartment_config;
using test::make_map;
using test::quick_scan;
namespace scene = test::map_scene;

/// The same scan into our map and into an OcTree (insertPointCloud, world-frame points, same origin).
struct BothMaps {
  VoxelMap ours;
  octomap::OcTree tree;
};

BothMaps integrate_both(double res, std::size_t rings, std::size_t columns) {
  const scene::BoxWorld world{scene::compartment().room, {{{1.0, 2.4, 0.011}, {1.3, 2.7, 3.011}}}};
  BothMaps b{make_map(compartment_config(res)), octomap::OcTree(res)};
  b.tree.setClampingThresMin(0.12);
  b.tree.setClampingThresMax(0.97);
  Pose pose = scene::compartment_sensor_pose();
  for (int k = 0; k < 2; ++k) {
    pose.position += Eigen::Vector3d(0.3, 0.2, -0.1) * k;
    const auto pts = quick_scan(world, pose, rings, columns);
    EXPECT_TRUE(b.ours.integrate_points(pts, pose, k).ok());
    octomap::Pointcloud cloud;
    for (const auto& p : pts) {
      const Eigen::Vector3d w = pose.transform(p.cast<double>());
      cloud.push_back(static_cast<float>(w.x()), static_cast<float>(w.y()), static_cast<float>(w.z()));
    }
    const Eigen::Vector3d& o = pose.position;
    b.tree.insertPointCloud(
        cloud, octomap::point3d(static_cast<float>(o.x()), static_cast<float>(o.y()), static_cast<float>(o.z())), 20.0);
  }
  return b;
}

TEST(OctomapInterchange, ScanIntegrationAgreesWithOctomapInsertPointCloud) {
  for (double res : {0.1, 0.05}) {
    const BothMaps b = integrate_both(res, 32, 256);
    const OctreeComparison cmp = compare_with_octree(b.ours, b.tree);
    EXPECT_GT(cmp.both_known, 10000U);
    EXPECT_GE(cmp.agreement(), 0.99) << res;
    // Neither knows much the other does not.
    EXPECT_LT(static_cast<double>(cmp.octree_only + cmp.map_only), 0.01 * static_cast<double>(cmp.both_known)) << res;
  }
}

TEST(OctomapInterchange, BinaryRoundTripKeepsTheOccupancy) {
  const BothMaps b = integrate_both(0.1, 32, 256);
  std::stringstream bt;
  ASSERT_TRUE(write_octomap_binary(b.ours, bt).ok());
  VoxelMap back = make_map(compartment_config(0.1));
  auto stats = read_octomap_binary(bt, back);
  ASSERT_TRUE(stats.ok()) << stats.error().message;
  EXPECT_DOUBLE_EQ(stats->file_resolution_m, 0.1);
  EXPECT_EQ(stats->leaves_outside, 0U);
  std::size_t known = 0;
  for (VoxelIndex v = 0; v < b.ours.voxel_count(); ++v) {
    ASSERT_EQ(back.occupancy(v), b.ours.occupancy(v)) << v;
    known += b.ours.occupancy(v) != Occupancy::kUnknown;
  }
  EXPECT_EQ(stats->voxels_set, known);
}

TEST(OctomapInterchange, CoarserPriorFillsEveryFineVoxelInItsLeaves) {
  MapConfig coarse_cfg = compartment_config(0.1);
  VoxelMap coarse = make_map(coarse_cfg);
  const Index3 i{12, 9, 7};
  coarse.set_log_odds(coarse.grid().linear(i), coarse.clamp_max_log_odds());
  std::stringstream bt;
  ASSERT_TRUE(write_octomap_binary(coarse, bt).ok());
  VoxelMap fine = make_map(compartment_config(0.05));
  auto stats = read_octomap_binary(bt, fine);
  ASSERT_TRUE(stats.ok()) << stats.error().message;
  EXPECT_EQ(stats->voxels_set, 8U);
  const Eigen::Vector3d c = coarse.grid().center_of(i);
  for (double dx : {-0.025, 0.025}) {
    for (double dy : {-0.025, 0.025}) {
      for (double dz : {-0.025, 0.025}) {
        EXPECT_EQ(fine.occupancy_at(c + Eigen::Vector3d(dx, dy, dz)), Occupancy::kOccupied);
      }
    }
  }
  EXPECT_EQ(fine.occupancy_at(c + Eigen::Vector3d(0.075, 0, 0)), Occupancy::kUnknown);
}

TEST(OctomapInterchange, RefusesGarbageAndFinerFiles) {
  VoxelMap m = make_map(compartment_config(0.1));
  std::stringstream garbage("this is not an octree\n\x01\x02\x03");
  auto bad = read_octomap_binary(garbage, m);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("not a binary OcTree"), std::string::npos);
  std::stringstream empty;
  EXPECT_FALSE(read_octomap_binary(empty, m).ok());
  // A truncated stream: the header of a real file without its data.
  VoxelMap src = make_map(compartment_config(0.1));
  src.set_log_odds(100, src.clamp_max_log_odds());
  std::stringstream full;
  ASSERT_TRUE(write_octomap_binary(src, full).ok());
  const std::string text = full.str();
  std::stringstream truncated(text.substr(0, text.size() - 2));
  EXPECT_FALSE(read_octomap_binary(truncated, m).ok());
  // Finer than the map.
  VoxelMap fine = make_map(compartment_config(0.05));
  fine.set_log_odds(100, fine.clamp_max_log_odds());
  std::stringstream fine_bt;
  ASSERT_TRUE(write_octomap_binary(fine, fine_bt).ok());
  auto finer = read_octomap_binary(fine_bt, m);
  ASSERT_FALSE(finer.ok());
  EXPECT_NE(finer.error().message.find("finer"), std::string::npos) << finer.error().message;
}

TEST(OctomapInterchange, TruncatedOrCorruptedStreamsAreRefusedNeverCrash) {
  // OctoMap's own reader recurses without bounds on bad node bits; ours checks the structure first.
  VoxelMap src = make_map(compartment_config(0.1));
  for (VoxelIndex v = 0; v < src.voxel_count(); v += 97) src.set_log_odds(v, src.clamp_max_log_odds());
  std::stringstream full;
  ASSERT_TRUE(write_octomap_binary(src, full).ok());
  const std::string text = full.str();
  VoxelMap m = make_map(compartment_config(0.1));
  std::size_t refused = 0;
  for (std::size_t len = 0; len < text.size(); len += 1 + len / 16) {
    std::stringstream cut(text.substr(0, len));
    refused += !read_octomap_binary(cut, m).ok();
  }
  std::size_t tries = 0;
  for (std::size_t len = 0; len < text.size(); len += 1 + len / 16) ++tries;
  EXPECT_EQ(refused, tries);  // every proper prefix is refused
  std::mt19937 rng(9);
  const std::size_t header = text.find("data\n") + 5;
  std::uniform_int_distribution<std::size_t> at(header, text.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int k = 0; k < 200; ++k) {
    std::string bad = text;
    for (int f = 0; f < 3; ++f) bad[at(rng)] = static_cast<char>(byte(rng));
    std::stringstream in(bad);
    auto r = read_octomap_binary(in, m);  // either a clean error or a readable tree; never a crash
    if (!r.ok()) {
      EXPECT_NE(r.error().message.find("octomap import"), std::string::npos);
    }
  }
}

TEST(OctomapInterchange, CoverageFileIsAColorOcTreeWithSeenAndUnseenColours) {
  VoxelMap m = make_map(test::room_config(0.1));
  test::paint_world(m, test::room_world());
  const Index3 near{10, 10, 0}, far{11, 10, 0}, never{12, 10, 0};
  m.mark_seen(m.grid().linear(near), 1.0);
  m.mark_seen(m.grid().linear(far), 2.5);
  std::stringstream ot;
  ASSERT_TRUE(write_coverage_octomap(m, 1.5, ot).ok());
  std::unique_ptr<octomap::AbstractOcTree> read(octomap::AbstractOcTree::read(ot));
  ASSERT_NE(read, nullptr);
  auto* tree = dynamic_cast<octomap::ColorOcTree*>(read.get());
  ASSERT_NE(tree, nullptr) << read->getTreeType();
  auto colour_at = [&](const Index3& i) {
    const Eigen::Vector3d c = m.grid().center_of(i);
    const octomap::ColorOcTreeNode* n =
        tree->search(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z()));
    EXPECT_NE(n, nullptr);
    EXPECT_TRUE(n != nullptr && tree->isNodeOccupied(n));
    return n != nullptr ? n->getColor() : octomap::ColorOcTreeNode::Color();
  };
  EXPECT_EQ(colour_at(near), octomap::ColorOcTreeNode::Color(30, 200, 60));
  EXPECT_EQ(colour_at(far), octomap::ColorOcTreeNode::Color(240, 200, 20));
  EXPECT_EQ(colour_at(never), octomap::ColorOcTreeNode::Color(220, 30, 30));
  const Eigen::Vector3d inside = m.grid().center_of(Index3{20, 20, 15});
  const octomap::ColorOcTreeNode* free_node =
      tree->search(static_cast<float>(inside.x()), static_cast<float>(inside.y()), static_cast<float>(inside.z()));
  ASSERT_NE(free_node, nullptr);
  EXPECT_FALSE(tree->isNodeOccupied(free_node));
}

}  // namespace
}  // namespace ballast::map
