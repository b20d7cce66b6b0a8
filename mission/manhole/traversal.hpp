#pragma once
// Flying through a confirmed manhole (issue 8; DESIGN §1 "Transit"; docs/manholes.md):
//   approach  — the mission flies the robot to the approach point, approach_distance_m in front of the
//               opening along its normal, at the opening's centre height;
//   reconfirm — hovering there, the opening must be re-detected reconfirm_hits times within the time
//               and scan budget; the re-detections (a closer, better view) refine the opening and the path;
//   align     — yaw to face along the normal, settle on the axis;
//   through   — a straight, slow path along the axis to exit_distance_m beyond the wall, yaw along the
//               normal; the robot's offset from the axis must stay within the clearance budget
//               (opening − robot footprint)/2 − tracking_margin_m until its rear has cleared the wall;
//   done, or abort → back out: straight back along the normal to the approach plane, then to the
//               approach point; the mission decides what next (another manhole, a new approach).
// Pure computation: the caller feeds detections and poses with their times; nothing allocates after
// construction.
#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "mission/manhole/manhole_detector.hpp"
#include "mission/manhole/manhole_tracker.hpp"

namespace ballast::mission {

struct TraversalParams {
  /// m, default 1.75. Approach point in front of the opening (issue 8, after the paper's detector).
  double approach_distance_m = 1.75;
  /// m, default 1.75. End of the through-path beyond the wall.
  double exit_distance_m = 1.75;
  /// m/s, default 0.4. Speed along the through-path (slow against the 1.0 m/s nominal). 0.3 until session 15:
  /// with the mission's cross-track gain on the through flight the offset from the axis does not grow at 0.4
  /// (odd_tank's 0.5 m manholes, in the wall's zone: 0.031 → 0.020 m largest, 0.018 → 0.014 m mean; sim18 0.030 →
  /// 0.032 m, 0.015 m mean either way; docs/mission.md, session 15).
  double through_speed_mps = 0.4;
  /// m/s, default 0.3. Speed of the back-out path.
  double back_out_speed_mps = 0.3;
  /// m, default 0.25. Spacing of the path waypoints.
  double waypoint_spacing_m = 0.25;
  RobotClearance robot;
  /// m, default 0.03. Subtracted from the geometric clearance to form the tracking budget (a 0.6 m manhole
  /// leaves the 0.38 m robot 0.11 m a side: the budget is 0.08 m).
  double tracking_margin_m = 0.03;
  /// m, default 0.75. The budget is enforced from this far before the robot's front reaches the wall …
  double check_ahead_m = 0.75;
  /// m, default 0.1. … until its rear is this far past the wall (then forward is the safe way out).
  double clear_behind_m = 0.1;
  /// default 3. Matching re-detections needed at the approach point.
  std::uint32_t reconfirm_hits = 3;
  /// s, default 5. Time budget for the re-detections, from arrival at the approach point.
  double reconfirm_timeout_s = 5.0;
  /// default 50. Scan budget for the re-detections (scans observed while reconfirming): 5 s at the
  /// OS0's 10 Hz, so at 20 Hz the scan budget ends the wait first.
  std::uint32_t reconfirm_max_scans = 50;
  /// m, default 0.2. A re-detection matches when its centre is within this of the planned opening …
  double reconfirm_gate_m = 0.2;
  /// deg, default 10. … and its normal within this angle.
  double reconfirm_gate_deg = 10.0;
  /// m, default 0.2. Arrival at the approach point.
  double arrive_tolerance_m = 0.2;
  /// deg, default 5. Yaw error accepted to start through.
  double align_yaw_tolerance_deg = 5.0;
  /// s, default 10. Time budget to align.
  double align_timeout_s = 10.0;

  [[nodiscard]] Status validate() const;
};

struct TraversalWaypoint {
  Eigen::Vector3d position_enu = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  double speed_mps = 0.0;
};

enum class TraversalPhase : std::uint8_t { kIdle, kApproach, kReconfirm, kAlign, kThrough, kDone, kBackOut, kAborted };
enum class TraversalAbort : std::uint8_t {
  kNone,
  kNoFit,           ///< the (refined) opening is too small for the robot with its clearance
  kNotReconfirmed,  ///< too few matching re-detections within the time/scan budget
  kAlignTimeout,    ///< could not settle on the axis in time
  kTrackingError,   ///< left the clearance budget in the opening
  kAxisBlocked,     ///< the map has structure on the axis in front of or behind the opening (fit_axis_distances)
};

/// m: how far back along the axis an aborted flight regains the axis (back_out_legs).
inline constexpr double kBackOutRecentreM = 0.25;

/// The back-out after an abort, from the robot at `from_enu` on the axis through `centre_enu` along `normal_enu`
/// (into the next compartment) to the flight's start `start_enu` (on the axis, `start_distance_m` in front of the
/// wall plane): the corner points after `from_enu`, in order (1 or 2; lines between them are the path). While in
/// front of the start's plane the robot goes back along the axis *and onto it* — the axis point kBackOutRecentreM
/// further back (at most the start's plane) — then to the start. A robot aborts because it is off the axis; a
/// path that kept the offset would let a vehicle drifting sideways drift on into the rim (odd_tank, docs/mission.md),
/// while towards the axis only adds clearance on the near side and leaves at least the centred one on the far side.
std::size_t back_out_legs(const Eigen::Vector3d& centre_enu, const Eigen::Vector3d& normal_enu,
                          const Eigen::Vector3d& from_enu, const Eigen::Vector3d& start_enu, double start_distance_m,
                          std::array<Eigen::Vector3d, 2>& out);

/// How far in front of the opening the flight through it starts and how far beyond it ends (along its axis).
struct AxisDistances {
  double approach_m = 0.0;
  double exit_m = 0.0;
  bool approach_shortened = false;  ///< under TraversalParams::approach_distance_m: the map had structure there
  bool exit_shortened = false;      ///< under TraversalParams::exit_distance_m
  bool approach_blocked = false;    ///< no approach distance leaves the robot a free leg and stop: do not fly
  bool exit_blocked = false;        ///< no exit distance does
  [[nodiscard]] bool blocked() const { return approach_blocked || exit_blocked; }
};

/// The robot may stop with its centre at a point (and turn there: it arrives at the approach point from
/// anywhere, and the next mode leaves the exit point at any heading).
using AxisStopFree = std::function<bool(const Eigen::Vector3d& centre_enu)>;
/// The robot may fly straight between two points with the through heading.
using AxisLegFree = std::function<bool(const Eigen::Vector3d& from_enu, const Eigen::Vector3d& to_enu)>;

/// The approach and exit distances the map leaves room for: the nominal ones (TraversalParams) where they are
/// free, else the largest shorter ones, in kAxisFitStepM steps, down to the least the traversal's checks need:
/// the robot's length + check_ahead_m (1.13 m) either side — in front the budget's check starts with the robot
/// settled on the axis, and a known passage flown back starts at the first flight's exit. A side is `blocked`
/// when no leg is free, and the approach side also when no stop is (the robot turns there); an exit with no free
/// stop keeps the largest free leg (the robot gets there at the through heading). The legs checked are the parts
/// of the through path outside the wall's zone (from its end to the stop): the opening itself is the detector's. Why:
/// the approach and exit points lie 1.75 m off the wall whatever stands there — a web frame 1.9 m behind a manhole put
/// the exit point in the turning box's collision, and a back-out to the approach point there passed 9 mm from it (a
/// random layout, session 17). `wall_keep_out_m`: the legs start at least this far from the wall's plane (the caller's
/// map holds the wall plate itself in voxels up to a voxel off it: the mission passes the leg box's half length + 1.5
/// voxels).
AxisDistances fit_axis_distances(const OpeningCandidate& opening, const TraversalParams& params,
                                 const AxisStopFree& stop_free, const AxisLegFree& leg_free,
                                 double wall_keep_out_m = 0.0);

/// m: the step of fit_axis_distances' walk towards the wall.
inline constexpr double kAxisFitStepM = 0.05;

const char* to_string(TraversalPhase phase);
const char* to_string(TraversalAbort reason);

/// The robot's offset from the opening's axis (the line through its centre along its normal).
struct AxisError {
  double along_m = 0.0;     ///< along the normal from the wall plane; < 0 in front
  double lateral_m = 0.0;   ///< along the opening's width axis
  double vertical_m = 0.0;  ///< along its height axis
  double yaw_error_rad = 0.0;
  double lateral_budget_m = 0.0;   ///< allowed |lateral_m| at this yaw error
  double vertical_budget_m = 0.0;  ///< allowed |vertical_m|
};

/// The offset of `robot_enu` from `opening`'s axis, its normal taken as the direction of travel, for a body of
/// `params.robot` that should head `through_yaw_rad` (ManholeTraversal::axis_error is this with its opening; a
/// known passage flown backwards passes the opening with its normal reversed).
AxisError axis_error(const OpeningCandidate& opening, double through_yaw_rad, const Pose& robot_enu,
                     const TraversalParams& params);

/// The robot is in the wall's zone: from check_ahead_m before its front reaches the wall until its rear is
/// clear_behind_m past it.
bool in_wall_zone(const AxisError& error, const TraversalParams& params);
/// The through phase's rule: in the wall's zone and off the axis by more than the clearance budget.
bool outside_clearance_budget(const AxisError& error, const TraversalParams& params);

class ManholeTraversal {
 public:
  /// `params` must validate (asserted in debug builds). Sizes the path buffers.
  explicit ManholeTraversal(const TraversalParams& params);

  /// Starts with a confirmed opening: plans the approach and through paths at the nominal distances, phase
  /// kApproach. Aborts at once (kNoFit, phase kAborted) when the robot does not fit through it.
  TraversalPhase begin(const OpeningCandidate& opening, TimeNs now_ns);
  /// The approach and exit distances to plan with (fit_axis_distances; clamped to the nominal ones and the
  /// least the checks need), and plans again. Before the through phase only (ignored after: the path is flown);
  /// `blocked` aborts (kAxisBlocked, phase kAborted, no back-out: the robot is not in the wall's zone yet). Kept
  /// until the next begin().
  void set_axis_distances(const AxisDistances& distances);
  [[nodiscard]] const AxisDistances& axis_distances() const { return distances_; }
  /// One scan's detections (any phase; only used while reconfirming). The budgets are evaluated in
  /// update(), with its clock; `now_ns` is the scan's time, kept for symmetry with update().
  void observe(TimeNs now_ns, std::span<const OpeningCandidate> detections);
  /// Advances with the robot's pose (guidance rate) and returns the phase.
  TraversalPhase update(TimeNs now_ns, const Pose& robot_enu);

  [[nodiscard]] TraversalPhase phase() const { return phase_; }
  [[nodiscard]] TraversalAbort abort_reason() const { return abort_; }
  /// The opening being traversed (refined after reconfirmation).
  [[nodiscard]] const OpeningCandidate& opening() const { return opening_; }
  [[nodiscard]] const Pose& approach_pose() const { return approach_; }
  [[nodiscard]] const Pose& exit_pose() const { return exit_; }
  /// Approach point → exit point, straight along the normal through the opening's centre.
  [[nodiscard]] std::span<const TraversalWaypoint> through_path() const { return {through_.data(), through_count_}; }
  /// Valid in kBackOut/kAborted: from where the abort happened back to the approach point.
  [[nodiscard]] std::span<const TraversalWaypoint> back_out_path() const { return {back_out_.data(), back_out_count_}; }
  [[nodiscard]] const AxisError& last_error() const { return last_error_; }
  /// The axis error of `robot_enu` against the current opening (also what update() checks).
  [[nodiscard]] AxisError axis_error(const Pose& robot_enu) const;

 private:
  void plan();
  void abort(TraversalAbort reason, const Eigen::Vector3d& from_enu);
  static std::size_t line(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double spacing_m, double yaw_rad,
                          double speed_mps, std::vector<TraversalWaypoint>& out, std::size_t count);

  TraversalParams params_;
  TraversalPhase phase_ = TraversalPhase::kIdle;
  TraversalAbort abort_ = TraversalAbort::kNone;
  OpeningCandidate opening_;
  double yaw_rad_ = 0.0;
  AxisDistances distances_;
  Pose approach_;
  Pose exit_;
  std::vector<TraversalWaypoint> through_;
  std::size_t through_count_ = 0;
  std::vector<TraversalWaypoint> back_out_;
  std::size_t back_out_count_ = 0;
  AxisError last_error_;
  TimeNs phase_start_ns_ = 0;
  // Re-detections while reconfirming.
  std::uint32_t reconfirm_hits_ = 0;
  std::uint32_t reconfirm_scans_ = 0;
  Eigen::Vector3d sum_centre_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_normal_ = Eigen::Vector3d::Zero();
  double sum_width_ = 0.0;
  double sum_height_ = 0.0;
};

}  // namespace ballast::mission
