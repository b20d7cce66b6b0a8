#pragma once
// Confirmation of manhole detections over several scans, and the choice of the manhole to fly through.
//
// A single scan can be fooled (a dropout, a transient occlusion); the tracker associates each scan's
// candidates with tracks (gated on centre, normal and size), keeps a running average of each track,
// and calls a track confirmed once it has `confirm_hits` hits whose centres agree within
// `max_centre_spread_m`. Tracks missed in more than `max_misses` scans of the wall in a row are dropped.
// Fixed capacity: after construction nothing allocates.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/result.hpp"
#include "mission/manhole/manhole_detector.hpp"

namespace ballast::mission {

struct ManholeTrackerParams {
  /// default 3. Consistent hits before a track is confirmed (the paper's detector: "stable after several hits").
  std::uint32_t confirm_hits = 3;
  /// m, default 0.15. A candidate joins a track whose centre is at most this far from it.
  double gate_centre_m = 0.15;
  /// deg, default 10. … and whose normal is within this angle.
  double gate_normal_deg = 10.0;
  /// m, default 0.15. … and whose width and height each differ by at most this.
  double gate_size_m = 0.15;
  /// m, default 0.05. A track confirms only while the RMS distance of its hits from their mean is below this.
  double max_centre_spread_m = 0.05;
  /// default 5. A track is dropped once it has missed more than this many scans of the wall in a row.
  std::uint32_t max_misses = 5;
  /// default 8. Tracks held at most; further new candidates are counted and ignored.
  std::uint32_t max_tracks = 8;
  /// default 20. The average is exact over the first `averaging_window` hits, then exponential with weight
  /// 1/averaging_window, so a long hover keeps adapting to a better view.
  std::uint32_t averaging_window = 20;

  [[nodiscard]] Status validate() const;
};

struct OpeningTrack {
  std::uint32_t id = 0;       ///< unique within the tracker, increasing
  OpeningCandidate estimate;  ///< averaged centre, normal, width and height
  std::uint32_t hits = 0;
  std::uint32_t misses = 0;      ///< scans of the wall in a row without a hit
  double centre_spread_m = 0.0;  ///< RMS distance of the hits' centres from the average
  bool confirmed = false;
};

class ManholeTracker {
 public:
  explicit ManholeTracker(const ManholeTrackerParams& params);

  /// One scan's result. A report without a wall (status not kOk) says nothing about the openings and
  /// changes nothing; a wall without candidates counts a miss on every track.
  void update(const DetectionReport& report);
  /// One scan's candidates in a wall that was seen.
  void update(std::span<const OpeningCandidate> candidates);
  void clear();

  [[nodiscard]] std::span<const OpeningTrack> tracks() const { return {tracks_.data(), track_count_}; }
  [[nodiscard]] const ManholeTrackerParams& params() const { return params_; }
  /// Candidates ignored because every track slot was in use.
  [[nodiscard]] std::uint64_t dropped_for_capacity() const { return dropped_for_capacity_; }

 private:
  ManholeTrackerParams params_;
  std::vector<OpeningTrack> tracks_;   ///< capacity max_tracks; the first track_count_ are live
  std::vector<std::uint8_t> matched_;  ///< per track, this update
  std::size_t track_count_ = 0;
  std::uint32_t next_id_ = 1;
  std::uint64_t dropped_for_capacity_ = 0;
};

/// The robot's cross-section as it flies through an opening, level and facing along the normal.
struct RobotClearance {
  double width_m = 0.38;   ///< RMF-Owl class robot, 0.38 × 0.38 × 0.24 m (DESIGN §1)
  double length_m = 0.38;  ///< along the direction of flight
  double height_m = 0.24;
  /// m, default 0.05. Least free space each side (and above/below) for an opening to count as passable.
  double min_side_clearance_m = 0.05;

  /// The robot fits through an opening of this size with the clearance on every side.
  [[nodiscard]] bool fits(double opening_width_m, double opening_height_m) const {
    return opening_width_m >= width_m + 2.0 * min_side_clearance_m &&
           opening_height_m >= height_m + 2.0 * min_side_clearance_m;
  }
};

/// Index in `tracks` of the confirmed opening the robot fits through whose centre is nearest the next
/// compartment's centre; nullopt when there is none.
std::optional<std::size_t> choose_manhole(std::span<const OpeningTrack> tracks, const Eigen::Vector3d& next_centre_enu,
                                          const RobotClearance& robot);

}  // namespace ballast::mission
