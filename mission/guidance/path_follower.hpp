#pragma once
// Guidance: turns a Path into position/velocity/yaw setpoints for the autopilot at the control rate
// (DESIGN §3: guidance/control, 50–100 Hz). A reference point moves along the path with a speed
// profile — the nominal speed, each segment's limit, slower through corners, a deceleration ramp into
// every stop and the end — and the setpoint is that point with its velocity as feed-forward. The
// reference waits for the vehicle (it never leads by more than `max_lead_m`), so a slow vehicle is
// never pulled off the path towards a point far ahead.
//
// Pure and allocation-free after construction: set_path copies into storage sized by the config.
#include <cstddef>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/geometry.hpp"
#include "core/result.hpp"
#include "core/time.hpp"
#include "mission/guidance/path.hpp"

namespace ballast::mission {

struct GuidanceConfig {
  double nominal_speed_mps = 1.0;  ///< > 0: cruise speed (the paper: 1.0 m/s sim, 0.85 m/s field)
  double max_accel_mps2 = 1.0;     ///< > 0: along-path acceleration and braking of the reference
  double corner_sharpness = 4.0;   ///< >= 0: k in v_corner = v · cos(turn)^k (0: corners at full speed)
  /// >= 0: also v_corner ≤ √(a · R), R the radius of the arc a corner of turn θ between segments of lengths
  /// l₁, l₂ stands for, ½·min(l₁, l₂) / tan(θ/2): a path of many short chords (a rounded corner) turns as sharply
  /// as its chords are short, which the turn angle of each chord alone does not see. 0 = off. 1 m/s², as along
  /// the path: at 2 m/s² a GVI flight ran 0.08 m off its path (docs/planning.md); rounded corners flown without it
  /// overshot a climb's top by 0.17 m into a ceiling longitudinal (sim18 K1, measured).
  double max_lateral_accel_mps2 = 1.0;
  /// >= 0: the largest half-width b of the arc a fly-through corner is flown on (0 = off: the reference turns on
  /// the corner point, so every corner is flown at the speed its turn allows on a polyline). With b > 0 the
  /// reference leaves the incoming segment b before the corner and joins the outgoing one b after it on the circle
  /// tangent to both, and the setpoint carries the arc's centripetal acceleration as feed-forward — a rounded path
  /// of short chords is then one smooth curve instead of many small kinks the position loop must absorb. b is also
  /// at most half of either segment (arcs never overlap) and small enough that the arc stays within
  /// `corner_blend_tolerance_m` of the corner point. An arc is flown at v ≤ √(a·R) in space (a =
  /// max_lateral_accel_mps2, R = b / tan(θ/2)), braked to before it, instead of the polyline's cos^k rule; a stop,
  /// a near-reversal (> 170°) and a corner whose arc would be flown below 0.1 m/s stay sharp. Needs
  /// max_lateral_accel_mps2 > 0.
  double corner_blend_m = 0.0;
  /// > 0: how far inside a corner its arc may pass (m): the distance from the corner point to the arc's middle.
  double corner_blend_tolerance_m = 0.02;
  double max_yaw_rate_radps = 0.8;  ///< > 0: yaw setpoint rate limit
  double max_lead_m = 0.6;          ///< > 0: the reference stops when this far ahead of the vehicle
  /// >= 0: path following instead of trajectory tracking along the path (0 = off). The reference point moves on
  /// no further than this ahead of the vehicle *along the path* (the vehicle's offset from it projected on the
  /// path's direction), while the speed profile and the velocity fed forward run on as before. A vehicle that
  /// trails its reference on a curve is pulled along the chord to it and cuts inside the curve — by ≈ L²/2R for
  /// a lag L on an arc of radius R (0.2 m behind on a 0.3 m arc: 0.07 m) — so holding the lag short keeps the
  /// vehicle on the path's curves; the position loop then corrects mostly across the path.
  double max_lag_m = 0.0;
  /// true: an arc's speed limit √(a·R) and the reference's speed on it are speeds in space (the path parameter
  /// runs 1/k faster on the arc, k = θ / 2 tan(θ/2) its length per unit of the polyline it replaces), the reference
  /// brakes to it before the arc, and the speed fed forward is continuous. false: session 8's arcs — the limit
  /// √(a·R)/k on the path parameter and k·v in space on the arc, a step down by k where the arc begins and up
  /// where it ends (k = 0.79 for a right angle, 0.18 for 166°), which the vehicle overshoots.
  bool arc_speed_in_space = true;
  /// >= 0 (1/s): the vehicle's offset across the path, fed forward as velocity towards the path at this rate
  /// (0 = off). The autopilot's position loop adds its own gain (PX4's MPC_XY_P 0.95/s), so the offset across is
  /// corrected at their sum and along the path as before. For the flights that need centimetres (a manhole's
  /// through path): a steady push leaves an offset ∝ 1/((MPC_XY_P + this) · MPC_XY_VEL_P_ACC).
  double cross_track_gain_per_s = 0.0;
  /// >= 0 (m/s²): the reference brakes into a stop (a waypoint whose limit is 0: a stop, the path's end, a sharp
  /// corner flown at 0) at no more than this, and at max_accel_mps2 everywhere else (0 = max_accel_mps2 there too).
  /// The vehicle trails a braking reference and runs past the stop by about its lag; at a stop the planner's box
  /// is often as close to structure as its margin allows (a turn in place beside a wall), so a flight that may
  /// accelerate harder between its viewpoints can still come to rest as gently as before.
  double stop_accel_mps2 = 0.0;
  double arrival_tolerance_m = 0.12;  ///< > 0: a stop (and the end) counts as reached within this distance
  double yaw_tolerance_rad = 0.08;    ///< > 0: a stop's yaw counts as reached within this
  std::size_t max_waypoints = 8192;   ///< > 0: capacity of the path storage (set_path refuses longer paths)
};

Status validate(const GuidanceConfig& config);

/// The arc guidance flies a fly-through corner on (GuidanceConfig::corner_blend_m): the circle tangent to the
/// segments before → at and at → after, leaving the first `half_width_m` before the corner and joining the second
/// as far after it.
struct CornerArc {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  ///< from the arc's start towards the centre
  Eigen::Vector3d t_in = Eigen::Vector3d::Zero();    ///< unit direction of the incoming segment
  double radius_m = 0.0;
  double turn_rad = 0.0;
  /// The arc's point at u ∈ [0, 1] (0 its start on the incoming segment, ½ its middle, 1 its end).
  [[nodiscard]] Eigen::Vector3d point(double u) const;
};

/// The half-width b guidance gives the corner at `at` (0 = flown sharp): min(blend_m, half of either segment,
/// tolerance_m / tan(θ/4) — the arc's middle passes b·tan(θ/4) inside the corner point); 0 for a turn under
/// 0.06° or over 170° (a near-reversal) or a null segment. PathFollower uses it (with the stop, end and arc-speed
/// rules besides), and a planner checking the sweep of the arc it will fly.
double corner_blend_half_width(const Eigen::Vector3d& before, const Eigen::Vector3d& at, const Eigen::Vector3d& after,
                               double blend_m, double tolerance_m);
/// The arc of half-width b > 0 at the corner `at` (precondition: corner_blend_half_width gave b or more).
CornerArc corner_arc(const Eigen::Vector3d& before, const Eigen::Vector3d& at, const Eigen::Vector3d& after,
                     double half_width_m);

struct GuidanceSetpoint {
  Eigen::Vector3d position_enu_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_enu_mps = Eigen::Vector3d::Zero();       ///< feed-forward
  Eigen::Vector3d acceleration_enu_mps2 = Eigen::Vector3d::Zero();  ///< feed-forward (along the path)
  double yaw_rad = 0.0;
  double yaw_rate_radps = 0.0;  ///< feed-forward: the yaw setpoint's rate (SET_POSITION_TARGET_LOCAL_NED yaw_rate)
};

class PathFollower {
 public:
  explicit PathFollower(const GuidanceConfig& config);

  /// Starts following `path` from the vehicle's current pose (the path should begin near it). An empty
  /// path holds the current pose. Fails (and keeps the previous path) if the path exceeds max_waypoints or
  /// holds a non-finite coordinate.
  Status set_path(std::span<const Waypoint> path, const Pose& vehicle_pose_enu);
  /// Replaces the tunables (speeds, corners, tolerances) between paths, without allocating: refuses an invalid
  /// config or one with a different max_waypoints (the storage is sized at construction). Takes effect with the
  /// next set_path.
  Status set_config(const GuidanceConfig& config);
  /// Holds `position` with `yaw` (a path of one stop).
  void hold(const Eigen::Vector3d& position_enu_m, double yaw_rad);

  /// One control step. `now_ns` must not go backwards.
  GuidanceSetpoint update(TimeNs now_ns, const Pose& vehicle_pose_enu);

  /// Guidance's own time to fly `path` (s), for a prediction: the reference run from rest at the path's first
  /// waypoint, stepped every `tick_ns`, with an ideal vehicle that is always at the reference and its yaw
  /// setpoint — the speed profile, the corners' arcs, the stops and their turns, without the vehicle's lag.
  /// At most `limit_ns` (then that); NaN when set_path refuses the path. Uses this follower's storage (no
  /// allocation) and leaves it holding the path's end: a follower kept for predictions, not the one flying.
  [[nodiscard]] double reference_time_s(std::span<const Waypoint> path, TimeNs tick_ns, TimeNs limit_ns);

  /// True once the last waypoint is reached (position, yaw if fixed, dwell done).
  [[nodiscard]] bool finished() const { return finished_; }
  /// Index of the waypoint the reference is heading to.
  [[nodiscard]] std::size_t target_index() const { return segment_ + 1 < count_ ? segment_ + 1 : count_ - 1; }
  /// Distance from the vehicle to the reference point at the last update (m).
  [[nodiscard]] double tracking_error_m() const { return tracking_error_m_; }
  /// The part of that distance across the path's direction at the reference (m): how far the vehicle is beside
  /// its path, lag excluded (0 on a one-point path).
  [[nodiscard]] double cross_track_error_m() const { return cross_track_error_m_; }
  /// Arc length of the reference along the path (m) and the path's total length.
  [[nodiscard]] double progress_m() const { return s_m_; }
  [[nodiscard]] double length_m() const { return count_ > 0 ? s_at_[count_ - 1] : 0.0; }
  [[nodiscard]] const GuidanceConfig& config() const { return config_; }

 private:
  [[nodiscard]] double speed_limit_at(std::size_t waypoint) const;
  /// Braking into stops gentler than max_accel_mps2 (GuidanceConfig::stop_accel_mps2).
  [[nodiscard]] bool gentle_stops() const {
    return config_.stop_accel_mps2 > 0.0 && config_.stop_accel_mps2 < config_.max_accel_mps2;
  }
  [[nodiscard]] Eigen::Vector3d point_at(double s_m) const;
  /// The corner arc at waypoint i (its half-width b along the path; 0 = none) for the current path.
  [[nodiscard]] double blend_half_width(std::size_t i) const;
  struct Reference {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    Eigen::Vector3d tangent = Eigen::Vector3d::Zero();    ///< unit direction of travel (zero on a null segment)
    Eigen::Vector3d curvature = Eigen::Vector3d::Zero();  ///< d tangent / d(arc length): towards the centre, 1/R
    double speed_scale = 1.0;  ///< k: arc length per unit of path parameter s (θ / 2 tan(θ/2) on an arc, else 1)
    std::size_t corner = 0;    ///< the waypoint whose arc the reference is on (0: on a segment)
  };
  /// The reference at path parameter s on the current segment: the polyline, or a corner's arc within b of it.
  [[nodiscard]] Reference reference_at(double s_m) const;

  GuidanceConfig config_;
  std::vector<Waypoint> path_;     // capacity max_waypoints
  std::vector<double> s_at_;       // arc length at each waypoint
  std::vector<double> v_limit_;    // speed limit at each waypoint after the backward braking pass
  std::vector<double> blend_m_;    // half-width of the corner arc at each waypoint (0 = a sharp corner)
  std::vector<double> to_stop_m_;  // path length from each waypoint to the next one whose limit is 0
  std::size_t count_ = 0;
  std::size_t segment_ = 0;  // the reference is on [segment_, segment_ + 1]
  double s_m_ = 0.0;
  double v_mps_ = 0.0;
  double yaw_rad_ = 0.0;
  TimeNs last_ns_ = -1;
  TimeNs dwell_until_ns_ = -1;
  bool at_stop_ = false;
  bool finished_ = true;
  double tracking_error_m_ = 0.0;
  double cross_track_error_m_ = 0.0;
};

}  // namespace ballast::mission
