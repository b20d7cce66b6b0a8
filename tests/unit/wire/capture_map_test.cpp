// `ouster map`: a real capture integrated into the project's voxel map and written as a .bt that OctoMap
// itself reads back, every return's voxel occupied, the sensor's own voxel free.
#include "wire/capture_map.hpp"

#include <cmath>
#include <fstream>
#include <sstream>

#include <octomap/OcTree.h>

#include <gtest/gtest.h>

#include "drivers/ouster/ouster_metadata.hpp"
#include "support/paths.hpp"
#include "wire_test_support.hpp"

namespace ballast::wire {
namespace {

namespace ouster = drivers::ouster;
using namespace test_support;

TEST(CaptureMap, RealCaptureMapsToABtOctomapReadsWithEveryReturnOccupied) {
  auto info = ouster::load_metadata(metadata(kRng19128));
  ASSERT_TRUE(info.ok());
  CaptureMapOptions options;
  options.resolution_m = 0.2;  // coarse: the test is about the plumbing, the map's own tests cover accuracy
  options.max_range_m = 8.0;
  std::stringstream bt;
  auto summary = map_ouster_pcap(capture(kRng19128), *info, options, bt);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  EXPECT_EQ(summary->frames, 1U);
  EXPECT_EQ(summary->frames_integrated, 1U);
  EXPECT_GT(summary->occupied_voxels, 500U);
  EXPECT_GT(summary->free_voxels, summary->occupied_voxels) << "rays carve more than their ends fill";

  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(bt)) << "OctoMap must read what we wrote";
  EXPECT_DOUBLE_EQ(tree.getResolution(), 0.2);
  std::uint64_t occupied_leaves = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    const double size = it.getSize();
    const auto n = static_cast<std::uint64_t>(std::llround(std::pow(size / 0.2, 3)));  // pruned leaves hold n voxels
    if (tree.isNodeOccupied(*it)) occupied_leaves += n;
  }
  EXPECT_EQ(occupied_leaves, summary->occupied_voxels);

  // Every return within range lands in an occupied voxel (a voxel both hit and passed through in one scan
  // counts as a hit, OctoMap's insertPointCloud rule).
  std::size_t checked = 0;
  std::size_t occupied = 0;
  std::size_t midpoints = 0;
  std::size_t midpoints_free = 0;
  OusterCaptureHandlers handlers;
  handlers.on_frame = [&](const LidarScan& scan) {
    for (std::size_t i = 0; i < scan.size(); ++i) {
      const Eigen::Vector3f& p = scan.points_sensor[i];
      // Within max range as the map measures it: from the sensor origin (the beam offset and the
      // lidar-to-sensor transform make that differ from range_mm by centimetres).
      if (scan.range_mm[i] == 0 || p.norm() > 7.99F) continue;
      const octomap::OcTreeNode* node = tree.search(p.x(), p.y(), p.z());
      ++checked;
      occupied += node != nullptr && tree.isNodeOccupied(node) ? 1U : 0U;
      if (p.norm() < 4.0F) continue;
      // Half-way along a long ray: space the beam passed through.
      const Eigen::Vector3f m = 0.5F * p;
      const octomap::OcTreeNode* mid = tree.search(m.x(), m.y(), m.z());
      ++midpoints;
      midpoints_free += mid != nullptr && !tree.isNodeOccupied(mid) ? 1U : 0U;
    }
  };
  ASSERT_TRUE(decode_ouster_pcap(capture(kRng19128), *info, {}, handlers).ok());
  EXPECT_GT(checked, 5'000U);
  EXPECT_EQ(occupied, checked);
  ASSERT_GT(midpoints, 1'000U);
  // Not all: a half-way voxel can hold another beam's return (a branch, a car roof seen from above).
  EXPECT_GT(static_cast<double>(midpoints_free), 0.9 * static_cast<double>(midpoints));
}

TEST(CaptureMap, PoseFileErrorsNameTheLine) {
  ballast::test::TempDir dir("wire-map");
  const auto good = dir.write("good.txt", "# x y z qw qx qy qz\n1 2 0.5 1 0 0 0\n");
  auto poses = load_pose_file(good);
  ASSERT_TRUE(poses.ok()) << poses.error().message;
  ASSERT_EQ(poses->size(), 1U);
  EXPECT_EQ(poses->at(0).position, Eigen::Vector3d(1, 2, 0.5));
  const auto short_line = dir.write("short.txt", "1 2 3 1 0 0\n");
  EXPECT_NE(load_pose_file(short_line).error().message.find("short.txt:1: expected 7 numbers"), std::string::npos);
  const auto bad_q = dir.write("q.txt", "\n0 0 0 2 0 0 0\n");
  EXPECT_NE(load_pose_file(bad_q).error().message.find("q.txt:2: quaternion norm 2"), std::string::npos);
  const auto word = dir.write("w.txt", "0 0 zero 1 0 0 0\n");
  EXPECT_NE(load_pose_file(word).error().message.find("'zero' is not a finite number"), std::string::npos);
}

TEST(CaptureMap, ASensorPoseMovesTheMap) {
  auto info = ouster::load_metadata(metadata(kLegacy32));
  ASSERT_TRUE(info.ok());
  CaptureMapOptions options;
  options.resolution_m = 0.25;
  options.max_range_m = 6.0;
  options.poses = {Pose{Eigen::Vector3d(100.0, -50.0, 2.0), Eigen::Quaterniond::Identity()}};
  std::stringstream bt;
  auto summary = map_ouster_pcap(capture(kLegacy32), *info, options, bt);
  ASSERT_TRUE(summary.ok()) << summary.error().message;
  const Eigen::Vector3d centre = 0.5 * (summary->bounds_min_m + summary->bounds_max_m);
  EXPECT_NEAR(centre.x(), 100.0, 7.0);
  EXPECT_NEAR(centre.y(), -50.0, 7.0);
  EXPECT_GT(summary->occupied_voxels, 100U);
}

}  // namespace
}  // namespace ballast::wire
