#include "mission/manhole/traversal.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>

namespace ballast::mission {

namespace {

double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }

Error traversal_error(const char* field, const char* why) {
  return Error{std::string("manhole traversal parameter ") + field + ": " + why};
}

}  // namespace

const char* to_string(TraversalPhase phase) {
  switch (phase) {
    case TraversalPhase::kIdle:
      return "idle";
    case TraversalPhase::kApproach:
      return "approach";
    case TraversalPhase::kReconfirm:
      return "reconfirm";
    case TraversalPhase::kAlign:
      return "align";
    case TraversalPhase::kThrough:
      return "through";
    case TraversalPhase::kDone:
      return "done";
    case TraversalPhase::kBackOut:
      return "back-out";
    case TraversalPhase::kAborted:
      return "aborted";
  }
  return "unknown";
}

const char* to_string(TraversalAbort reason) {
  switch (reason) {
    case TraversalAbort::kNone:
      return "none";
    case TraversalAbort::kNoFit:
      return "the robot does not fit through the opening with its clearance";
    case TraversalAbort::kNotReconfirmed:
      return "the opening was not re-confirmed within the budget";
    case TraversalAbort::kAlignTimeout:
      return "could not align on the opening's axis in time";
    case TraversalAbort::kTrackingError:
      return "tracking error beyond the clearance budget";
    case TraversalAbort::kAxisBlocked:
      return "the map has structure on the opening's axis, in front of or behind it";
  }
  return "unknown";
}

namespace {

/// The least approach distance: the robot's length + check_ahead_m in front (the budget's check starts with the
/// robot settled on the axis).
double least_approach_m(const TraversalParams& p) { return p.robot.length_m + p.check_ahead_m; }

/// The least exit distance: done (within arrive_tolerance_m of the exit) only with the rear clear_behind_m past,
/// and no less than the least approach — a known passage flown back starts at the first flight's exit.
double least_exit_m(const TraversalParams& p) {
  return std::max(0.5 * p.robot.length_m + p.clear_behind_m + p.arrive_tolerance_m, least_approach_m(p));
}

}  // namespace

Status TraversalParams::validate() const {
  struct Positive {
    const char* name;
    double value;
  };
  const Positive positives[] = {
      {"approach_distance_m", approach_distance_m}, {"exit_distance_m", exit_distance_m},
      {"through_speed_mps", through_speed_mps},     {"back_out_speed_mps", back_out_speed_mps},
      {"waypoint_spacing_m", waypoint_spacing_m},   {"reconfirm_timeout_s", reconfirm_timeout_s},
      {"reconfirm_gate_m", reconfirm_gate_m},       {"arrive_tolerance_m", arrive_tolerance_m},
      {"align_timeout_s", align_timeout_s},         {"robot.width_m", robot.width_m},
      {"robot.length_m", robot.length_m},           {"robot.height_m", robot.height_m},
  };
  for (const auto& p : positives) {
    if (!(std::isfinite(p.value) && p.value > 0.0)) return traversal_error(p.name, "must be a finite value > 0");
  }
  if (!(std::isfinite(tracking_margin_m) && tracking_margin_m >= 0.0)) {
    return traversal_error("tracking_margin_m", "must be >= 0");
  }
  if (!(std::isfinite(check_ahead_m) && check_ahead_m >= 0.0)) return traversal_error("check_ahead_m", "must be >= 0");
  if (!(std::isfinite(clear_behind_m) && clear_behind_m >= 0.0))
    return traversal_error("clear_behind_m", "must be >= 0");
  if (!(std::isfinite(robot.min_side_clearance_m) && robot.min_side_clearance_m >= 0.0)) {
    return traversal_error("robot.min_side_clearance_m", "must be >= 0");
  }
  if (reconfirm_hits == 0) return traversal_error("reconfirm_hits", "must be > 0");
  if (reconfirm_max_scans < reconfirm_hits) return traversal_error("reconfirm_max_scans", "must be >= reconfirm_hits");
  if (!(reconfirm_gate_deg > 0.0 && reconfirm_gate_deg < 90.0))
    return traversal_error("reconfirm_gate_deg", "must be in (0, 90)");
  if (!(align_yaw_tolerance_deg > 0.0 && align_yaw_tolerance_deg < 45.0)) {
    return traversal_error("align_yaw_tolerance_deg", "must be in (0, 45)");
  }
  if (exit_distance_m < least_exit_m(*this)) {
    return traversal_error("exit_distance_m",
                           "must leave room for check_ahead_m and the robot (a known passage flown back starts there)");
  }
  if (approach_distance_m < robot.length_m + check_ahead_m) {
    return traversal_error("approach_distance_m", "must leave room for check_ahead_m and half the robot in front");
  }
  if ((approach_distance_m + exit_distance_m) / waypoint_spacing_m > 1000.0) {
    return traversal_error("waypoint_spacing_m", "gives more than 1000 waypoints per path");
  }
  return {};
}

namespace {

/// One side of fit_axis_distances: the distance from `nominal_m` down to `least_m` (from the wall, along `direction`)
/// whose stop is free with the leg from `leg_start_m` to it; else, with `leg_only_ok`, the largest with a free leg;
/// else blocked.
void fit_side(const OpeningCandidate& o, double direction, double nominal_m, double least_m, double leg_start_m,
              bool leg_only_ok, const AxisStopFree& stop_free, const AxisLegFree& leg_free, double& out_m,
              bool& shortened, bool& blocked) {
  const auto at = [&](double d) -> Eigen::Vector3d { return o.centre_enu + direction * d * o.normal_enu; };
  std::optional<double> leg_only;
  // nominal, nominal − step, …, while above the least; then the least itself (the step need not divide the span).
  const auto steps = static_cast<int>(std::ceil((nominal_m - least_m) / kAxisFitStepM - 1e-9));
  for (int k = 0; k <= steps; ++k) {
    const double d = k < steps ? nominal_m - kAxisFitStepM * k : least_m;
    if (!leg_free(at(std::min(leg_start_m, d)), at(d))) continue;
    if (stop_free(at(d))) {
      out_m = d;
      shortened = k > 0;
      return;
    }
    if (!leg_only) leg_only = d;
  }
  if (leg_only && leg_only_ok) {
    out_m = *leg_only;
    shortened = *leg_only < nominal_m;
    return;
  }
  out_m = nominal_m;
  blocked = true;
}

}  // namespace

AxisDistances fit_axis_distances(const OpeningCandidate& opening, const TraversalParams& params,
                                 const AxisStopFree& stop_free, const AxisLegFree& leg_free, double wall_keep_out_m) {
  AxisDistances d{params.approach_distance_m, params.exit_distance_m};
  const double half_length = 0.5 * params.robot.length_m;
  // The wall's zone (in_wall_zone) is the opening's; the legs are the rest of the through path. The robot turns at
  // the approach point (it arrives from anywhere): no free stop there is blocked. It reaches the exit at the through
  // heading, along a free leg, and the next mode steps clear first (MissionRunner::step_clear).
  fit_side(opening, -1.0, params.approach_distance_m, least_approach_m(params),
           std::max(half_length + params.check_ahead_m, wall_keep_out_m), false, stop_free, leg_free, d.approach_m,
           d.approach_shortened, d.approach_blocked);
  fit_side(opening, +1.0, params.exit_distance_m, least_exit_m(params),
           std::max(half_length + params.clear_behind_m, wall_keep_out_m), true, stop_free, leg_free, d.exit_m,
           d.exit_shortened, d.exit_blocked);
  return d;
}

ManholeTraversal::ManholeTraversal(const TraversalParams& params) : params_(params) {
  assert(params_.validate().ok());
  const auto capacity = static_cast<std::size_t>(
      std::ceil((params_.approach_distance_m + params_.exit_distance_m) / params_.waypoint_spacing_m) + 3.0);
  through_.resize(capacity);
  back_out_.resize(capacity);
}

std::size_t ManholeTraversal::line(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double spacing_m,
                                   double yaw_rad, double speed_mps, std::vector<TraversalWaypoint>& out,
                                   std::size_t count) {
  const double length = (to - from).norm();
  const auto steps = static_cast<std::size_t>(std::max(1.0, std::ceil(length / spacing_m)));
  const std::size_t first = count == 0 ? 0 : 1;  // a continuing line does not repeat its start
  for (std::size_t k = first; k <= steps && count < out.size(); ++k) {
    const double s = static_cast<double>(k) / static_cast<double>(steps);
    out[count++] = TraversalWaypoint{from + s * (to - from), yaw_rad, speed_mps};
  }
  return count;
}

void ManholeTraversal::plan() {
  const Eigen::Vector3d& n = opening_.normal_enu;
  yaw_rad_ = std::atan2(n.y(), n.x());
  const Eigen::Quaterniond facing(Eigen::AngleAxisd(yaw_rad_, Eigen::Vector3d::UnitZ()));
  approach_ = Pose{opening_.centre_enu - distances_.approach_m * n, facing};
  exit_ = Pose{opening_.centre_enu + distances_.exit_m * n, facing};
  through_count_ = line(approach_.position, exit_.position, params_.waypoint_spacing_m, yaw_rad_,
                        params_.through_speed_mps, through_, 0);
}

TraversalPhase ManholeTraversal::begin(const OpeningCandidate& opening, TimeNs now_ns) {
  opening_ = opening;
  opening_.normal_enu.normalize();
  opening_.width_axis_enu = Eigen::Vector3d::UnitZ().cross(opening_.normal_enu).normalized();
  abort_ = TraversalAbort::kNone;
  back_out_count_ = 0;
  reconfirm_hits_ = 0;
  reconfirm_scans_ = 0;
  sum_centre_.setZero();
  sum_normal_.setZero();
  sum_width_ = 0.0;
  sum_height_ = 0.0;
  phase_start_ns_ = now_ns;
  distances_ = AxisDistances{params_.approach_distance_m, params_.exit_distance_m};
  plan();
  phase_ = TraversalPhase::kApproach;
  if (!params_.robot.fits(opening_.width_m, opening_.height_m)) {
    abort_ = TraversalAbort::kNoFit;
    back_out_count_ = 0;
    phase_ = TraversalPhase::kAborted;
  }
  return phase_;
}

void ManholeTraversal::set_axis_distances(const AxisDistances& distances) {
  if (phase_ != TraversalPhase::kApproach && phase_ != TraversalPhase::kReconfirm && phase_ != TraversalPhase::kAlign) {
    return;
  }
  distances_ = distances;
  distances_.approach_m = std::clamp(distances.approach_m, least_approach_m(params_), params_.approach_distance_m);
  distances_.exit_m = std::clamp(distances.exit_m, least_exit_m(params_), params_.exit_distance_m);
  distances_.approach_shortened = distances_.approach_m < params_.approach_distance_m;
  distances_.exit_shortened = distances_.exit_m < params_.exit_distance_m;
  plan();
  if (distances_.blocked()) {
    // Before the wall's zone (at most at the approach point, where the robot stops): nothing to back out of.
    abort_ = TraversalAbort::kAxisBlocked;
    back_out_count_ = 0;
    phase_ = TraversalPhase::kAborted;
  }
}

void ManholeTraversal::observe(TimeNs now_ns, std::span<const OpeningCandidate> detections) {
  (void)now_ns;
  if (phase_ != TraversalPhase::kReconfirm) return;
  ++reconfirm_scans_;
  const double cos_gate = std::cos(deg_to_rad(params_.reconfirm_gate_deg));
  const OpeningCandidate* match = nullptr;
  double best = params_.reconfirm_gate_m;
  for (const OpeningCandidate& c : detections) {
    const double distance = (c.centre_enu - opening_.centre_enu).norm();
    if (distance <= best && c.normal_enu.dot(opening_.normal_enu) >= cos_gate) {
      best = distance;
      match = &c;
    }
  }
  if (match == nullptr) return;
  ++reconfirm_hits_;
  sum_centre_ += match->centre_enu;
  sum_normal_ += match->normal_enu;
  sum_width_ += match->width_m;
  sum_height_ += match->height_m;
}

AxisError axis_error(const OpeningCandidate& opening, double through_yaw_rad, const Pose& robot_enu,
                     const TraversalParams& params) {
  AxisError e;
  const Eigen::Vector3d& n = opening.normal_enu;
  const Eigen::Vector3d& u = opening.width_axis_enu;
  const Eigen::Vector3d v = n.cross(u);
  const Eigen::Vector3d rel = robot_enu.position - opening.centre_enu;
  e.along_m = rel.dot(n);
  e.lateral_m = rel.dot(u);
  e.vertical_m = rel.dot(v);
  e.yaw_error_rad = wrap_angle_rad(robot_enu.yaw_rad() - through_yaw_rad);
  // A yawed box is wider across the opening: footprint = width·|cos ψ| + length·|sin ψ|.
  const double psi = std::abs(e.yaw_error_rad);
  const double footprint =
      params.robot.width_m * std::abs(std::cos(psi)) + params.robot.length_m * std::abs(std::sin(psi));
  e.lateral_budget_m = 0.5 * (opening.width_m - footprint) - params.tracking_margin_m;
  e.vertical_budget_m = 0.5 * (opening.height_m - params.robot.height_m) - params.tracking_margin_m;
  return e;
}

bool in_wall_zone(const AxisError& e, const TraversalParams& params) {
  const double half_length = 0.5 * params.robot.length_m;
  return e.along_m >= -(half_length + params.check_ahead_m) && e.along_m <= half_length + params.clear_behind_m;
}

bool outside_clearance_budget(const AxisError& e, const TraversalParams& params) {
  return in_wall_zone(e, params) &&
         (std::abs(e.lateral_m) > e.lateral_budget_m || std::abs(e.vertical_m) > e.vertical_budget_m);
}

std::size_t back_out_legs(const Eigen::Vector3d& centre_enu, const Eigen::Vector3d& normal_enu,
                          const Eigen::Vector3d& from_enu, const Eigen::Vector3d& start_enu, double start_distance_m,
                          std::array<Eigen::Vector3d, 2>& out) {
  const double along = (from_enu - centre_enu).dot(normal_enu);
  std::size_t count = 0;
  if (along > -start_distance_m) {
    // Back onto the axis within kBackOutRecentreM of travel along it (never beyond the start's plane).
    const double to = std::max(-start_distance_m, along - kBackOutRecentreM);
    out[count++] = centre_enu + to * normal_enu;
  }
  if (count == 0 || (out[count - 1] - start_enu).norm() > 1e-6) out[count++] = start_enu;
  return count;
}

AxisError ManholeTraversal::axis_error(const Pose& robot_enu) const {
  return mission::axis_error(opening_, yaw_rad_, robot_enu, params_);
}

void ManholeTraversal::abort(TraversalAbort reason, const Eigen::Vector3d& from_enu) {
  abort_ = reason;
  phase_ = TraversalPhase::kBackOut;
  back_out_count_ = 0;
  back_out_[back_out_count_++] = TraversalWaypoint{from_enu, yaw_rad_, params_.back_out_speed_mps};
  std::array<Eigen::Vector3d, 2> legs{};
  const std::size_t count = back_out_legs(opening_.centre_enu, opening_.normal_enu, from_enu, approach_.position,
                                          distances_.approach_m, legs);
  Eigen::Vector3d at = from_enu;
  for (std::size_t k = 0; k < count; ++k) {
    back_out_count_ =
        line(at, legs[k], params_.waypoint_spacing_m, yaw_rad_, params_.back_out_speed_mps, back_out_, back_out_count_);
    at = legs[k];
  }
}

TraversalPhase ManholeTraversal::update(TimeNs now_ns, const Pose& robot_enu) {
  last_error_ = axis_error(robot_enu);
  const double elapsed_s = ns_to_seconds(now_ns - phase_start_ns_);
  switch (phase_) {
    case TraversalPhase::kIdle:
    case TraversalPhase::kDone:
    case TraversalPhase::kAborted:
      break;
    case TraversalPhase::kApproach:
      if ((robot_enu.position - approach_.position).norm() <= params_.arrive_tolerance_m) {
        phase_ = TraversalPhase::kReconfirm;
        phase_start_ns_ = now_ns;
        reconfirm_hits_ = 0;
        reconfirm_scans_ = 0;
      }
      break;
    case TraversalPhase::kReconfirm:
      if (reconfirm_hits_ >= params_.reconfirm_hits) {
        const double k = static_cast<double>(reconfirm_hits_);
        opening_.centre_enu = sum_centre_ / k;
        opening_.normal_enu = sum_normal_.normalized();
        opening_.width_axis_enu = Eigen::Vector3d::UnitZ().cross(opening_.normal_enu).normalized();
        opening_.width_m = sum_width_ / k;
        opening_.height_m = sum_height_ / k;
        plan();
        if (!params_.robot.fits(opening_.width_m, opening_.height_m)) {
          abort(TraversalAbort::kNoFit, robot_enu.position);
        } else {
          phase_ = TraversalPhase::kAlign;
          phase_start_ns_ = now_ns;
        }
      } else if (elapsed_s > params_.reconfirm_timeout_s || reconfirm_scans_ >= params_.reconfirm_max_scans) {
        abort(TraversalAbort::kNotReconfirmed, robot_enu.position);
      }
      break;
    case TraversalPhase::kAlign: {
      // Settled on the axis at the approach point, facing along the normal, with half the budget to spare.
      const AxisError& e = last_error_;
      const bool on_axis = std::abs(e.lateral_m) <= 0.5 * e.lateral_budget_m &&
                           std::abs(e.vertical_m) <= 0.5 * e.vertical_budget_m &&
                           std::abs(e.along_m + distances_.approach_m) <= params_.arrive_tolerance_m;
      if (on_axis && std::abs(e.yaw_error_rad) <= deg_to_rad(params_.align_yaw_tolerance_deg)) {
        phase_ = TraversalPhase::kThrough;
        phase_start_ns_ = now_ns;
      } else if (elapsed_s > params_.align_timeout_s) {
        abort(TraversalAbort::kAlignTimeout, robot_enu.position);
      }
      break;
    }
    case TraversalPhase::kThrough: {
      const AxisError& e = last_error_;
      if (outside_clearance_budget(e, params_)) {
        abort(TraversalAbort::kTrackingError, robot_enu.position);
      } else if (e.along_m >= distances_.exit_m - params_.arrive_tolerance_m) {
        phase_ = TraversalPhase::kDone;
        phase_start_ns_ = now_ns;
      }
      break;
    }
    case TraversalPhase::kBackOut:
      if ((robot_enu.position - approach_.position).norm() <= params_.arrive_tolerance_m) {
        phase_ = TraversalPhase::kAborted;
        phase_start_ns_ = now_ns;
      }
      break;
  }
  return phase_;
}

}  // namespace ballast::mission
