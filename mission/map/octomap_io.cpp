#include "mission/map/octomap_io.hpp"

#include <cmath>
#include <istream>
#include <ostream>
#include <sstream>
#include <string>

#include <octomap/ColorOcTree.h>

#include "mission/map/metrics.hpp"

namespace ballast::map {
namespace {

constexpr std::int64_t kKeyOffset = 32768;  // OcTreeBaseImpl::tree_max_val for tree depth 16

bool keys_in_range(const GridGeometry& g) {
  const Index3& o = g.origin_key();
  const Index3& d = g.dims();
  auto ok = [](std::int64_t lo, std::int64_t n) { return lo + kKeyOffset >= 0 && lo + n + kKeyOffset <= 65536; };
  return ok(o.x, d.x) && ok(o.y, d.y) && ok(o.z, d.z);
}

octomap::OcTreeKey key_of(const GridGeometry& g, const Index3& i) {
  const Index3& o = g.origin_key();
  return {static_cast<octomap::key_type>(o.x + i.x + kKeyOffset),
          static_cast<octomap::key_type>(o.y + i.y + kKeyOffset),
          static_cast<octomap::key_type>(o.z + i.z + kKeyOffset)};
}

template <class Tree>
void configure(Tree& tree, const VoxelMap& map) {
  const OccupancyModel& o = map.config().occupancy;
  tree.setProbHit(o.prob_hit);
  tree.setProbMiss(o.prob_miss);
  tree.setClampingThresMin(o.clamp_min);
  tree.setClampingThresMax(o.clamp_max);
  tree.setOccupancyThres(o.occupancy_threshold);
}

Error key_range_error(const VoxelMap& map) {
  std::ostringstream msg;
  msg << "octomap export: map bounds (" << map.grid().bounds().min_m.transpose() << ") .. ("
      << map.grid().bounds().max_m.transpose() << ") m lie beyond OctoMap's key range at " << map.grid().resolution_m()
      << " m";
  return Error{msg.str()};
}

/// Calls fn(Index3, VoxelIndex) for every known voxel, in memory order.
template <class Fn>
void for_each_known(const VoxelMap& map, Fn&& fn) {
  const GridGeometry& g = map.grid();
  const std::uint8_t* state = map.state_bytes().data();
  const Index3 d = g.dims();
  VoxelIndex v = 0;
  for (std::int32_t z = 0; z < d.z; ++z) {
    for (std::int32_t y = 0; y < d.y; ++y) {
      for (std::int32_t x = 0; x < d.x; ++x, ++v) {
        if ((state[v] & VoxelMap::kStateKnown) != 0) fn(Index3{x, y, z}, v);
      }
    }
  }
}

}  // namespace

Result<std::unique_ptr<octomap::OcTree>> to_octree(const VoxelMap& map) {
  if (!keys_in_range(map.grid())) return key_range_error(map);
  auto tree = std::make_unique<octomap::OcTree>(map.grid().resolution_m());
  configure(*tree, map);
  for_each_known(
      map, [&](const Index3& i, VoxelIndex v) { tree->setNodeValue(key_of(map.grid(), i), map.log_odds(v), true); });
  tree->updateInnerOccupancy();
  return tree;
}

Status write_octomap_binary(const VoxelMap& map, std::ostream& out) {
  auto tree = to_octree(map);
  if (!tree.ok()) return tree.error();
  if (!tree.value()->writeBinary(out) || !out) return Error{"octomap export: writing the .bt stream failed"};
  return {};
}

Status write_coverage_octomap(const VoxelMap& map, double delta_max_m, std::ostream& out) {
  if (!keys_in_range(map.grid())) return key_range_error(map);
  octomap::ColorOcTree tree(map.grid().resolution_m());
  configure(tree, map);
  const double delta_max_mm = delta_max_m * 1000.0;
  for_each_known(map, [&](const Index3& i, VoxelIndex v) {
    const octomap::OcTreeKey key = key_of(map.grid(), i);
    octomap::ColorOcTreeNode* node = tree.setNodeValue(key, map.log_odds(v), true);
    if (node == nullptr || map.occupancy(v) != Occupancy::kOccupied) return;
    const std::uint16_t seen_mm = surface_view_distance_mm(map, i);  // as λ_C counts it (metrics.hpp)
    if (seen_mm == VoxelMap::kUnseenMm) {
      node->setColor(220, 30, 30);  // never seen: red
    } else if (seen_mm <= delta_max_mm) {
      node->setColor(30, 200, 60);  // seen within δ_max: green
    } else {
      node->setColor(240, 200, 20);  // seen only from farther: yellow
    }
  });
  tree.updateInnerOccupancy();
  if (!tree.write(out) || !out) return Error{"octomap export: writing the .ot stream failed"};
  return {};
}

namespace {

// OcTree binary (.bt) layout (AbstractOccupancyOcTree::writeBinary, OccupancyOcTreeBase::writeBinaryNode):
// text header lines "# Octomap OcTree binary file", optional "# ..." comments, "id OcTree", "size <nodes>",
// "res <m>", "data", then the nodes depth first, two bytes each, two bits per child (01 free leaf, 10 occupied
// leaf, 11 inner node whose bytes follow, 00 none). OctoMap's reader recurses on those bits without a depth
// limit or a read check, so a truncated or corrupt stream overflows its stack; the structure is checked here,
// without recursion, before OctoMap sees it.
constexpr int kTreeDepth = 16;

Status check_octree_binary(const std::string& bytes, std::size_t* data_offset) {
  std::size_t pos = 0;
  auto next_line = [&](std::string* line) {
    const std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos) return false;
    *line = bytes.substr(pos, eol - pos);
    if (!line->empty() && line->back() == '\r') line->pop_back();
    pos = eol + 1;
    return true;
  };
  std::string line;
  if (!next_line(&line) || line.rfind("# Octomap OcTree binary file", 0) != 0) {
    return Error{
        "octomap import: the stream is not a binary OcTree (.bt) file (first line is not "
        "\"# Octomap OcTree binary file\")"};
  }
  std::string id;
  long long size = -1;
  double res = 0.0;
  bool data = false;
  while (!data && next_line(&line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "id") {
      words >> id;
    } else if (key == "size") {
      words >> size;
    } else if (key == "res") {
      words >> res;
    } else if (key == "data") {
      data = true;
    } else {
      return Error{"octomap import: unknown header line \"" + line.substr(0, 40) + "\" in the .bt stream"};
    }
  }
  if (!data) return Error{"octomap import: the .bt header ends without a \"data\" line (truncated?)"};
  if (id != "OcTree") return Error{"octomap import: the .bt stream holds a \"" + id + "\", not an OcTree"};
  if (!(std::isfinite(res) && res > 0.0)) return Error{"octomap import: the .bt header has no positive resolution"};
  if (size < 0) return Error{"octomap import: the .bt header has no node count"};
  *data_offset = pos;
  if (size == 0) return {};
  // Depth-first walk with an explicit stack: inner children still to read, per depth.
  int pending[kTreeDepth + 1] = {};
  long long nodes = 0;
  auto read_node = [&](int depth) -> Status {
    if (pos + 2 > bytes.size()) return Error{"octomap import: the .bt node data is truncated"};
    int inner = 0;
    for (int b = 0; b < 2; ++b) {
      const auto c = static_cast<unsigned char>(bytes[pos + static_cast<std::size_t>(b)]);
      for (int i = 0; i < 4; ++i) {
        const unsigned code = (c >> (2 * i)) & 3U;
        inner += code == 3U;
        nodes += code != 0U;  // "size" counts every node, leaves included
      }
    }
    pos += 2;
    if (inner > 0 && depth + 1 >= kTreeDepth) {
      return Error{"octomap import: the .bt node data is corrupt (inner node below the leaf level)"};
    }
    pending[depth] = inner;
    return {};
  };
  nodes = 1;  // the root
  if (Status st = read_node(0); !st.ok()) return st;
  int depth = 0;
  while (depth >= 0) {
    if (pending[depth] == 0) {
      --depth;
      continue;
    }
    --pending[depth];
    if (Status st = read_node(depth + 1); !st.ok()) return st;
    ++depth;
  }
  if (nodes != size) {
    std::ostringstream msg;
    msg << "octomap import: the .bt header announces " << size << " nodes but the data holds " << nodes;
    return Error{msg.str()};
  }
  return {};
}

}  // namespace

Result<PriorImportStats> read_octomap_binary(std::istream& in, VoxelMap& map) {
  std::string bytes;
  char chunk[4096];
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) bytes.append(chunk, static_cast<std::size_t>(in.gcount()));
  std::size_t data_offset = 0;
  if (Status st = check_octree_binary(bytes, &data_offset); !st.ok()) return st.error();
  std::istringstream checked(bytes);
  octomap::OcTree tree(0.1);
  if (!tree.readBinary(checked)) {
    return Error{"octomap import: OctoMap could not read the binary OcTree (.bt) stream"};
  }
  PriorImportStats stats;
  stats.file_resolution_m = tree.getResolution();
  const GridGeometry& g = map.grid();
  const double r = g.resolution_m();
  if (!(stats.file_resolution_m >= r * (1.0 - 1e-9))) {
    std::ostringstream msg;
    msg << "octomap import: the file's resolution " << stats.file_resolution_m << " m is finer than the map's " << r
        << " m; resample it first";
    return Error{msg.str()};
  }
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    ++stats.leaves;
    // The leaf's cube [min, min + size) in world metres; our voxels whose centres lie inside take its value.
    const double size = it.getSize();
    const octomap::point3d c = it.getCoordinate();
    const Eigen::Vector3d lo = Eigen::Vector3d(c.x(), c.y(), c.z()) - Eigen::Vector3d::Constant(0.5 * size);
    const Eigen::Vector3d g_lo = g.to_grid(lo);
    const Eigen::Vector3d g_hi = g.to_grid(lo + Eigen::Vector3d::Constant(size));
    // Centre k + 0.5 in [g_lo, g_hi) ⇔ k in [ceil(g_lo − 0.5), ceil(g_hi − 0.5)).
    Index3 a{static_cast<std::int32_t>(std::ceil(g_lo.x() - 0.5)), static_cast<std::int32_t>(std::ceil(g_lo.y() - 0.5)),
             static_cast<std::int32_t>(std::ceil(g_lo.z() - 0.5))};
    Index3 b{static_cast<std::int32_t>(std::ceil(g_hi.x() - 0.5)), static_cast<std::int32_t>(std::ceil(g_hi.y() - 0.5)),
             static_cast<std::int32_t>(std::ceil(g_hi.z() - 0.5))};
    const IndexBox box = IndexBox{a, b}.intersected(g.full_box());
    if (box.empty()) {
      ++stats.leaves_outside;
      continue;
    }
    const float lo_value = it->getLogOdds();
    for (std::int32_t z = box.min.z; z < box.max_exclusive.z; ++z) {
      for (std::int32_t y = box.min.y; y < box.max_exclusive.y; ++y) {
        for (std::int32_t x = box.min.x; x < box.max_exclusive.x; ++x) {
          map.set_log_odds(g.linear({x, y, z}), lo_value);
          ++stats.voxels_set;
        }
      }
    }
  }
  return stats;
}

OctreeComparison compare_with_octree(const VoxelMap& map, const octomap::OcTree& tree) {
  OctreeComparison cmp;
  const GridGeometry& g = map.grid();
  const Index3& o = g.origin_key();
  const unsigned depth = tree.getTreeDepth();
  std::uint64_t map_known = 0;
  for_each_known(map, [&](const Index3&, VoxelIndex) { ++map_known; });
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    const octomap::OcTreeKey k = it.getIndexKey();
    const std::int32_t span = 1 << (depth - it.getDepth());
    const bool tree_occupied = tree.isNodeOccupied(*it);
    const Index3 a{static_cast<std::int32_t>(k[0] - kKeyOffset - o.x),
                   static_cast<std::int32_t>(k[1] - kKeyOffset - o.y),
                   static_cast<std::int32_t>(k[2] - kKeyOffset - o.z)};
    const IndexBox box = IndexBox{a, {a.x + span, a.y + span, a.z + span}}.intersected(g.full_box());
    if (box.empty()) continue;
    for (std::int32_t z = box.min.z; z < box.max_exclusive.z; ++z) {
      for (std::int32_t y = box.min.y; y < box.max_exclusive.y; ++y) {
        for (std::int32_t x = box.min.x; x < box.max_exclusive.x; ++x) {
          const Occupancy ours = map.occupancy(g.linear({x, y, z}));
          if (ours == Occupancy::kUnknown) {
            ++cmp.octree_only;
            continue;
          }
          ++cmp.both_known;
          if ((ours == Occupancy::kOccupied) == tree_occupied) ++cmp.same_state;
        }
      }
    }
  }
  cmp.map_only = map_known - cmp.both_known;
  return cmp;
}

}  // namespace ballast::map
