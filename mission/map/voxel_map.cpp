#include "mission/map/voxel_map.hpp"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <cstring>
#include <sstream>

#include "mission/map/ray.hpp"

namespace ballast::map {
namespace {

// OctoMap's logodds() (octomap_utils.h): computed in double, stored as float.
float log_odds_of(double probability) { return static_cast<float>(std::log(probability / (1.0 - probability))); }

}  // namespace

const char* to_string(Occupancy o) {
  switch (o) {
    case Occupancy::kOutside:
      return "outside";
    case Occupancy::kUnknown:
      return "unknown";
    case Occupancy::kFree:
      return "free";
    case Occupancy::kOccupied:
      return "occupied";
  }
  return "?";
}

std::string ScanStats::describe() const {
  std::ostringstream s;
  switch (outcome) {
    case Outcome::kIntegrated:
      s << "scan at " << stamp_ns << " ns integrated: " << points << " points, " << returns_integrated << " returns, "
        << carved_beyond_range << " beyond max range (carved), " << carved_no_return << " no-returns carved, "
        << no_return_skipped << " no-returns skipped, " << returns_outside_map << " returns outside the map, "
        << dropped_invalid << " invalid (inf/NaN) dropped, " << dropped_too_close << " too close dropped; "
        << voxels_updated << " voxels updated";
      break;
    case Outcome::kRejectedTooManyPoints:
      s << "scan at " << stamp_ns << " ns refused: " << points
        << " points exceed map.max_points_per_scan = " << capacity;
      break;
    case Outcome::kRejectedPoseNotFinite:
      s << "scan at " << stamp_ns << " ns refused: the sensor pose is not finite or its quaternion is zero";
      break;
    case Outcome::kRejectedPoseOutside:
      s << "scan at " << stamp_ns << " ns refused: sensor origin (" << sensor_origin_world_m.transpose()
        << ") m is outside the map bounds";
      break;
  }
  return s.str();
}

Result<VoxelMap> VoxelMap::create(const MapConfig& config) {
  if (Status st = validate(config); !st.ok()) return st.error();
  auto grid =
      GridGeometry::create(config.bounds_world.inflated(config.margin_m), config.resolution_m, config.max_voxels);
  if (!grid.ok()) return grid.error();
  VoxelMap m;
  m.config_ = config;
  m.grid_ = grid.value();
  const OccupancyModel& o = config.occupancy;
  m.lo_hit_ = log_odds_of(o.prob_hit);
  m.lo_miss_ = log_odds_of(o.prob_miss);
  m.lo_min_ = log_odds_of(o.clamp_min);
  m.lo_max_ = log_odds_of(o.clamp_max);
  m.lo_threshold_ = log_odds_of(o.occupancy_threshold);
  m.hold_after_returns_ = config.hold_after_returns;
  const std::size_t n = m.grid_.voxel_count();
  m.state_.assign(n, 0);
  m.log_odds_.assign(n, 0.0F);
  m.view_mm_.assign(n, kUnseenMm);
  m.sides_.assign(n, 0);
  m.points_.assign(n, 0);
  m.marks_.assign(n, 0);
  m.end_voxels_.assign(config.max_points_per_scan, 0);
  m.task_counters_.assign(kMaxTasks, TaskCounters{});
  return m;
}

std::size_t VoxelMap::memory_bytes() const {
  return state_.size() + log_odds_.size() * sizeof(float) + view_mm_.size() * sizeof(std::uint16_t) + sides_.size() +
         points_.size() * sizeof(std::uint16_t) + marks_.size() + end_voxels_.size() * sizeof(VoxelIndex) +
         task_counters_.size() * sizeof(TaskCounters);
}

double VoxelMap::probability(VoxelIndex v) const {
  // OctoMap's probability(): 1 − 1 / (1 + e^logodds).
  return 1.0 - 1.0 / (1.0 + std::exp(static_cast<double>(log_odds_[v])));
}

void VoxelMap::set_log_odds(VoxelIndex v, float log_odds) {
  const float lo = std::clamp(log_odds, lo_min_, lo_max_);
  log_odds_[v] = lo;
  state_[v] = static_cast<std::uint8_t>((state_[v] & (kStateSeen | kStateHeld)) | kStateKnown |
                                        (lo >= lo_threshold_ ? kStateOccupied : 0U));
}

void VoxelMap::mark_seen(VoxelIndex v, double distance_m) {
  const double mm = std::round(std::max(0.0, distance_m) * 1000.0);
  const auto d = static_cast<std::uint16_t>(std::min(mm, static_cast<double>(kUnseenMm - 1)));
  if (d < view_mm_[v]) view_mm_[v] = d;
  state_[v] = static_cast<std::uint8_t>(state_[v] | kStateSeen);
}

void VoxelMap::clear() {
  std::fill(state_.begin(), state_.end(), std::uint8_t{0});
  std::fill(log_odds_.begin(), log_odds_.end(), 0.0F);
  std::fill(view_mm_.begin(), view_mm_.end(), kUnseenMm);
  std::fill(sides_.begin(), sides_.end(), std::uint8_t{0});
  std::fill(points_.begin(), points_.end(), std::uint16_t{0});
  std::fill(marks_.begin(), marks_.end(), std::uint8_t{0});
}

void VoxelMap::clear_coverage() {
  std::fill(view_mm_.begin(), view_mm_.end(), kUnseenMm);
  std::fill(sides_.begin(), sides_.end(), std::uint8_t{0});
  for (auto& s : state_) s = static_cast<std::uint8_t>(s & ~kStateSeen);
}

Status VoxelMap::copy_from(const VoxelMap& other) {
  if (!(grid_ == other.grid_)) return Error{"map copy_from: the two maps have different lattices"};
  if (lo_hit_ != other.lo_hit_ || lo_miss_ != other.lo_miss_ || lo_min_ != other.lo_min_ || lo_max_ != other.lo_max_ ||
      lo_threshold_ != other.lo_threshold_ || hold_after_returns_ != other.hold_after_returns_) {
    return Error{"map copy_from: the two maps have different occupancy models"};
  }
  std::copy(other.state_.begin(), other.state_.end(), state_.begin());
  std::copy(other.log_odds_.begin(), other.log_odds_.end(), log_odds_.begin());
  std::copy(other.view_mm_.begin(), other.view_mm_.end(), view_mm_.begin());
  std::copy(other.sides_.begin(), other.sides_.end(), sides_.begin());
  std::copy(other.points_.begin(), other.points_.end(), points_.begin());
  return {};
}

// ---- scan integration ----------------------------------------------------------------------------------
//
// Three phases, each split into tasks when a runner is given:
//   1. trace: walk every ray, store kMarkMiss in the scan mark of every voxel before its end voxel (a plain
//      byte store: no read, no dependency between steps), note each return's end voxel and the box the rays
//      span;
//   2. hits (single task): store kMarkHit on the end voxel of every return and count the point — after all
//      misses, so a voxel that is both is a hit, whatever the order the rays ran in;
//   3. apply: sweep the marks inside the rays' box, give each marked voxel one log-odds update, clear it.
// The result depends on no ordering between tasks, so it is the same with any number of them.

namespace {
constexpr std::uint8_t kMarkMiss = 1;
constexpr std::uint8_t kMarkHit = 2;
constexpr VoxelIndex kNoHit = 0xFFFF'FFFFU;
}  // namespace

struct VoxelMap::ScanJob {
  VoxelMap* map = nullptr;
  const Eigen::Vector3f* points = nullptr;
  std::size_t count = 0;
  const Eigen::Vector3f* dirs = nullptr;
  const std::uint8_t* column_valid = nullptr;
  std::size_t columns = 0;
  Eigen::Matrix3d rotation_grid;  // sensor → world rotation, scaled to grid units
  Eigen::Vector3d origin_grid;
  double min_range_sq = 0, max_range = 0, max_range_sq = 0, carve_range = 0;
  std::size_t tasks = 1;
  IndexBox sweep_box;  // phase 3: the rays' box
};

template <bool kConcurrent>
void VoxelMap::trace_range(const ScanJob& job, std::size_t begin, std::size_t end, TaskCounters& c) {
  const Index3 dims = grid_.dims();
  const std::int64_t stride_y = grid_.stride_y();
  const std::int64_t stride_z = grid_.stride_z();
  std::uint8_t* const marks = marks_.data();
  VoxelIndex* const ends = end_voxels_.data();
  auto mark_miss = [&](std::int64_t idx) {
    if constexpr (kConcurrent) {
      std::atomic_ref<std::uint8_t>(marks[idx]).store(kMarkMiss, std::memory_order_relaxed);  // a plain store
    } else {
      marks[idx] = kMarkMiss;
    }
  };
  auto grow = [&](const Index3& i) {
    c.box.min = {std::min(c.box.min.x, i.x), std::min(c.box.min.y, i.y), std::min(c.box.min.z, i.z)};
    c.box.max_exclusive = {std::max(c.box.max_exclusive.x, i.x + 1), std::max(c.box.max_exclusive.y, i.y + 1),
                           std::max(c.box.max_exclusive.z, i.z + 1)};
  };

  // Every voxel before a ray's end voxel is a miss; the end voxel is a hit (phase 2), a miss (the ray leaves the
  // map there) or untouched (a carving ray's last voxel, as in OctoMap).
  struct PendingRay {
    GridRay ray;
    std::size_t point = 0;
    bool is_hit = false;
    bool mark_last_free = false;
  };
  auto finish = [&](const PendingRay& r, std::int64_t last) {
    if (r.is_hit) {
      ends[r.point] = static_cast<VoxelIndex>(last);
    } else if (r.mark_last_free) {
      mark_miss(last);
    }
  };
  auto walk_one = [&](const PendingRay& r) {
    LinearWalk w(r.ray, stride_y, stride_z);
    for (std::int32_t n = r.ray.steps; n > 0; --n) {
      mark_miss(w.idx);
      w.step();
    }
    finish(r, w.idx);
  };
  auto walk_two = [&](const PendingRay& a, const PendingRay& b) {
    LinearWalk wa(a.ray, stride_y, stride_z);
    LinearWalk wb(b.ray, stride_y, stride_z);
    const std::int32_t common = std::min(a.ray.steps, b.ray.steps);
    for (std::int32_t n = common; n > 0; --n) {
      mark_miss(wa.idx);
      mark_miss(wb.idx);
      wa.step();
      wb.step();
    }
    for (std::int32_t n = a.ray.steps - common; n > 0; --n) {
      mark_miss(wa.idx);
      wa.step();
    }
    for (std::int32_t n = b.ray.steps - common; n > 0; --n) {
      mark_miss(wb.idx);
      wb.step();
    }
    finish(a, wa.idx);
    finish(b, wb.idx);
  };
  PendingRay pending;
  bool have_pending = false;

  for (std::size_t i = begin; i < end; ++i) {
    ends[i] = kNoHit;
    const Eigen::Vector3f& p = job.points[i];
    Eigen::Vector3d p_sensor;
    bool is_hit = true;
    if (!p.allFinite()) {
      if (!p.array().isNaN().all()) {
        ++c.dropped_invalid;
        continue;
      }
      const bool column_ok = job.column_valid == nullptr || job.column_valid[i % job.columns] != 0;
      if (job.carve_range <= 0.0 || job.dirs == nullptr || !column_ok || !job.dirs[i].allFinite()) {
        ++c.no_return_skipped;
        continue;
      }
      const Eigen::Vector3d d = job.dirs[i].cast<double>();
      const double norm = d.norm();
      if (!(norm > 1e-9)) {
        ++c.no_return_skipped;
        continue;
      }
      p_sensor = d * (job.carve_range / norm);
      is_hit = false;
      ++c.carved_no_return;
    } else {
      p_sensor = p.cast<double>();
      const double r2 = p_sensor.squaredNorm();
      if (r2 < job.min_range_sq) {
        ++c.dropped_too_close;
        continue;
      }
      if (r2 > job.max_range_sq) {
        p_sensor *= job.max_range / std::sqrt(r2);
        is_hit = false;
        ++c.carved_beyond_range;
      }
    }
    const Eigen::Vector3d end_grid = job.origin_grid + job.rotation_grid * p_sensor;
    const GridRay ray = make_grid_ray(job.origin_grid, end_grid, &dims);
    bool mark_last_free = false;  // OctoMap leaves the end voxel of a carving ray untouched
    if (ray.clipped) {
      if (is_hit) ++c.returns_outside_map;
      is_hit = false;
      mark_last_free = true;  // the ray passes through the edge voxel and leaves the map
    } else if (is_hit) {
      ++c.returns_integrated;
    }
    grow(ray.end);
    // Rays are walked two at a time: the two walks are independent dependency chains, which the CPU overlaps.
    if (have_pending) {
      walk_two(pending, {ray, i, is_hit, mark_last_free});
      have_pending = false;
    } else {
      pending = {ray, i, is_hit, mark_last_free};
      have_pending = true;
    }
  }
  if (have_pending) walk_one(pending);
}

void VoxelMap::apply_voxel(VoxelIndex v, std::uint8_t mark) {
  float lo = log_odds_[v];
  if (mark == kMarkHit) {
    lo += lo_hit_;
    if (lo > lo_max_) lo = lo_max_;
  } else {
    lo += lo_miss_;
    if (lo < lo_min_) lo = lo_min_;
  }
  log_odds_[v] = lo;
  state_[v] = static_cast<std::uint8_t>((state_[v] & (kStateSeen | kStateHeld)) | kStateKnown |
                                        (lo >= lo_threshold_ ? kStateOccupied : 0U));
}

void VoxelMap::apply_slabs(const IndexBox& box, std::int32_t z_begin, std::int32_t z_end, TaskCounters& c) {
  std::uint8_t* const marks = marks_.data();
  const auto width = static_cast<std::size_t>(box.max_exclusive.x - box.min.x);
  for (std::int32_t z = z_begin; z < z_end; ++z) {
    for (std::int32_t y = box.min.y; y < box.max_exclusive.y; ++y) {
      const std::size_t row = grid_.linear({box.min.x, y, z});
      auto handle = [&](std::size_t v) {
        const std::uint8_t m = marks[v];
        if (m == 0) return;
        marks[v] = 0;
        apply_voxel(static_cast<VoxelIndex>(v), m);
        ++c.voxels_updated;
      };
      std::size_t x = 0;
      for (; x + 8 <= width; x += 8) {  // eight at a time: most of the box is untouched by a scan
        std::uint64_t word;
        std::memcpy(&word, marks + row + x, sizeof word);
        if (word == 0) continue;
        for (std::size_t k = 0; k < 8; ++k) handle(row + x + k);
      }
      for (; x < width; ++x) handle(row + x);
    }
  }
}

namespace {
std::pair<std::size_t, std::size_t> chunk(std::size_t count, std::size_t tasks, std::size_t task) {
  return {count * task / tasks, count * (task + 1) / tasks};
}
}  // namespace

void VoxelMap::trace_task(void* context, std::size_t task) {
  const auto& job = *static_cast<const ScanJob*>(context);
  const auto [b, e] = chunk(job.count, job.tasks, task);
  job.map->trace_range<true>(job, b, e, job.map->task_counters_[task]);
}

void VoxelMap::apply_task(void* context, std::size_t task) {
  const auto& job = *static_cast<const ScanJob*>(context);
  const IndexBox& box = job.sweep_box;
  const auto [b, e] = chunk(static_cast<std::size_t>(box.max_exclusive.z - box.min.z), job.tasks, task);
  job.map->apply_slabs(box, box.min.z + static_cast<std::int32_t>(b), box.min.z + static_cast<std::int32_t>(e),
                       job.map->task_counters_[task]);
}

ScanStats VoxelMap::integrate_points(std::span<const Eigen::Vector3f> points_sensor, const Pose& sensor_pose_world,
                                     TimeNs stamp_ns, TaskRunner* runner,
                                     std::span<const Eigen::Vector3f> beam_dirs_sensor,
                                     std::span<const std::uint8_t> column_valid, std::size_t columns) {
  ScanStats stats;
  stats.stamp_ns = stamp_ns;
  stats.points = static_cast<std::uint32_t>(points_sensor.size());
  stats.sensor_origin_world_m = sensor_pose_world.position;
  if (points_sensor.size() > end_voxels_.size()) {
    stats.outcome = ScanStats::Outcome::kRejectedTooManyPoints;
    stats.capacity = end_voxels_.size();
    return stats;
  }
  const Eigen::Quaterniond& q = sensor_pose_world.orientation;
  if (!sensor_pose_world.position.allFinite() || !q.coeffs().allFinite() || !(q.norm() > 1e-9)) {
    stats.outcome = ScanStats::Outcome::kRejectedPoseNotFinite;
    return stats;
  }
  const Eigen::Vector3d origin_grid = grid_.to_grid(sensor_pose_world.position);
  const Index3 dims = grid_.dims();
  if (!(origin_grid.x() >= 0 && origin_grid.y() >= 0 && origin_grid.z() >= 0 && origin_grid.x() < dims.x &&
        origin_grid.y() < dims.y && origin_grid.z() < dims.z)) {
    stats.outcome = ScanStats::Outcome::kRejectedPoseOutside;
    return stats;
  }

  ScanJob job;
  job.map = this;
  job.points = points_sensor.data();
  job.count = points_sensor.size();
  job.dirs = beam_dirs_sensor.size() == points_sensor.size() ? beam_dirs_sensor.data() : nullptr;
  job.column_valid = (columns != 0 && column_valid.size() == columns) ? column_valid.data() : nullptr;
  job.columns = columns;
  job.rotation_grid = q.normalized().toRotationMatrix() * grid_.inv_resolution();
  job.origin_grid = origin_grid;
  job.min_range_sq = config_.min_range_m * config_.min_range_m;
  job.max_range = config_.max_range_m;
  job.max_range_sq = config_.max_range_m * config_.max_range_m;
  job.carve_range = config_.no_return_carve_range_m;

  const bool parallel = runner != nullptr && runner->concurrency() > 1;
  job.tasks = parallel ? std::min(kMaxTasks, 4 * runner->concurrency()) : 1;
  const Index3 origin_voxel{static_cast<std::int32_t>(origin_grid.x()), static_cast<std::int32_t>(origin_grid.y()),
                            static_cast<std::int32_t>(origin_grid.z())};
  for (std::size_t t = 0; t < job.tasks; ++t) {
    task_counters_[t] = TaskCounters{};
    task_counters_[t].box = {origin_voxel, {origin_voxel.x + 1, origin_voxel.y + 1, origin_voxel.z + 1}};
  }
  // Phase 1: trace.
  if (parallel) {
    runner->run(job.tasks, &VoxelMap::trace_task, &job);
  } else {
    trace_range<false>(job, 0, job.count, task_counters_[0]);
  }
  // Phase 2: hits, after every miss.
  for (std::size_t i = 0; i < job.count; ++i) {
    const VoxelIndex v = end_voxels_[i];
    if (v == kNoHit) continue;
    marks_[v] = kMarkHit;
    if (points_[v] != 0xFFFF) ++points_[v];
    note_points(v);
  }
  // Phase 3: one update per marked voxel, inside the rays' box (origin and every end voxel).
  job.sweep_box = task_counters_[0].box;
  for (std::size_t t = 1; t < job.tasks; ++t) {
    const IndexBox& b = task_counters_[t].box;
    IndexBox& s = job.sweep_box;
    s.min = {std::min(s.min.x, b.min.x), std::min(s.min.y, b.min.y), std::min(s.min.z, b.min.z)};
    s.max_exclusive = {std::max(s.max_exclusive.x, b.max_exclusive.x), std::max(s.max_exclusive.y, b.max_exclusive.y),
                       std::max(s.max_exclusive.z, b.max_exclusive.z)};
  }
  if (parallel) {
    runner->run(job.tasks, &VoxelMap::apply_task, &job);
  } else {
    apply_slabs(job.sweep_box, job.sweep_box.min.z, job.sweep_box.max_exclusive.z, task_counters_[0]);
  }

  for (std::size_t t = 0; t < job.tasks; ++t) {
    const TaskCounters& c = task_counters_[t];
    stats.returns_integrated += c.returns_integrated;
    stats.returns_outside_map += c.returns_outside_map;
    stats.carved_beyond_range += c.carved_beyond_range;
    stats.carved_no_return += c.carved_no_return;
    stats.no_return_skipped += c.no_return_skipped;
    stats.dropped_invalid += c.dropped_invalid;
    stats.dropped_too_close += c.dropped_too_close;
    stats.voxels_updated += c.voxels_updated;
  }
  return stats;
}

ScanStats VoxelMap::integrate_scan(const LidarScan& scan, const Pose& sensor_pose_world, TaskRunner* runner,
                                   std::span<const Eigen::Vector3f> beam_dirs_sensor) {
  return integrate_points(scan.points_sensor, sensor_pose_world, scan.stamp_ns, runner, beam_dirs_sensor,
                          scan.column_valid, scan.columns);
}

}  // namespace ballast::map
