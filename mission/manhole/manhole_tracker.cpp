#include "mission/manhole/manhole_tracker.hpp"

#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace ballast::mission {

namespace {

Error tracker_error(const char* field, const char* why) {
  return Error{std::string("manhole tracker parameter ") + field + ": " + why};
}

}  // namespace

Status ManholeTrackerParams::validate() const {
  if (confirm_hits == 0) return tracker_error("confirm_hits", "must be > 0");
  if (!(std::isfinite(gate_centre_m) && gate_centre_m > 0.0)) return tracker_error("gate_centre_m", "must be > 0");
  if (!(gate_normal_deg > 0.0 && gate_normal_deg < 90.0)) return tracker_error("gate_normal_deg", "must be in (0, 90)");
  if (!(std::isfinite(gate_size_m) && gate_size_m > 0.0)) return tracker_error("gate_size_m", "must be > 0");
  if (!(std::isfinite(max_centre_spread_m) && max_centre_spread_m > 0.0)) {
    return tracker_error("max_centre_spread_m", "must be > 0");
  }
  if (max_tracks == 0) return tracker_error("max_tracks", "must be > 0");
  if (averaging_window == 0) return tracker_error("averaging_window", "must be > 0");
  return {};
}

ManholeTracker::ManholeTracker(const ManholeTrackerParams& params) : params_(params) {
  assert(params_.validate().ok());
  tracks_.resize(params_.max_tracks);
  matched_.resize(params_.max_tracks, 0);
}

void ManholeTracker::clear() {
  track_count_ = 0;
  next_id_ = 1;
}

void ManholeTracker::update(const DetectionReport& report) {
  if (report.status != DetectionStatus::kOk) return;
  update(report.candidates);
}

void ManholeTracker::update(std::span<const OpeningCandidate> candidates) {
  const double cos_gate = std::cos(params_.gate_normal_deg * std::numbers::pi / 180.0);
  for (std::size_t t = 0; t < track_count_; ++t) matched_[t] = 0;
  for (const OpeningCandidate& c : candidates) {
    // Nearest unmatched track within every gate.
    std::size_t best = track_count_;
    double best_distance = std::numeric_limits<double>::max();
    for (std::size_t t = 0; t < track_count_; ++t) {
      if (matched_[t] != 0) continue;
      const OpeningCandidate& e = tracks_[t].estimate;
      const double distance = (c.centre_enu - e.centre_enu).norm();
      if (distance > params_.gate_centre_m || c.normal_enu.dot(e.normal_enu) < cos_gate ||
          std::abs(c.width_m - e.width_m) > params_.gate_size_m ||
          std::abs(c.height_m - e.height_m) > params_.gate_size_m) {
        continue;
      }
      if (distance < best_distance) {
        best_distance = distance;
        best = t;
      }
    }
    if (best == track_count_) {
      if (track_count_ == tracks_.size()) {
        ++dropped_for_capacity_;
        continue;
      }
      OpeningTrack& fresh = tracks_[track_count_];
      fresh = OpeningTrack{};
      fresh.id = next_id_++;
      fresh.estimate = c;
      fresh.hits = 1;
      matched_[track_count_] = 1;
      ++track_count_;
      fresh.confirmed = params_.confirm_hits <= 1;
      continue;
    }
    OpeningTrack& track = tracks_[best];
    matched_[best] = 1;
    ++track.hits;
    track.misses = 0;
    // Running mean and variance with weight 1/n (exact) up to the window, then exponential.
    const double alpha = 1.0 / static_cast<double>(std::min(track.hits, params_.averaging_window));
    OpeningCandidate& e = track.estimate;
    const Eigen::Vector3d delta = c.centre_enu - e.centre_enu;
    e.centre_enu += alpha * delta;
    const double variance = track.centre_spread_m * track.centre_spread_m;
    track.centre_spread_m = std::sqrt((1.0 - alpha) * (variance + alpha * delta.squaredNorm()));
    e.normal_enu = ((1.0 - alpha) * e.normal_enu + alpha * c.normal_enu).normalized();
    e.width_axis_enu = Eigen::Vector3d::UnitZ().cross(e.normal_enu).normalized();
    e.width_m += alpha * (c.width_m - e.width_m);
    e.height_m += alpha * (c.height_m - e.height_m);
    e.plane_rms_m += alpha * (c.plane_rms_m - e.plane_rms_m);
    e.plane_inliers = c.plane_inliers;
    e.open_pixels = c.open_pixels;
    e.edge_samples = c.edge_samples;
    track.confirmed = track.hits >= params_.confirm_hits && track.centre_spread_m <= params_.max_centre_spread_m;
  }
  // Misses, and removal of stale tracks (order kept, so the result does not depend on slot reuse).
  std::size_t kept = 0;
  for (std::size_t t = 0; t < track_count_; ++t) {
    OpeningTrack& track = tracks_[t];
    if (matched_[t] == 0 && ++track.misses > params_.max_misses) continue;
    if (kept != t) tracks_[kept] = track;
    ++kept;
  }
  track_count_ = kept;
}

std::optional<std::size_t> choose_manhole(std::span<const OpeningTrack> tracks, const Eigen::Vector3d& next_centre_enu,
                                          const RobotClearance& robot) {
  std::optional<std::size_t> best;
  double best_distance = std::numeric_limits<double>::max();
  for (std::size_t i = 0; i < tracks.size(); ++i) {
    const OpeningTrack& t = tracks[i];
    if (!t.confirmed || !robot.fits(t.estimate.width_m, t.estimate.height_m)) continue;
    const double distance = (t.estimate.centre_enu - next_centre_enu).norm();
    if (distance < best_distance) {
      best_distance = distance;
      best = i;
    }
  }
  return best;
}

}  // namespace ballast::mission
