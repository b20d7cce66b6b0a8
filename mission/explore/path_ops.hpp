#pragma once
// Path geometry for the exploration planner (docs/planning.md, "Volumetric exploration"): the directional
// similarity term of GBPlanner's exploration gain (dynamic time warping against a straight reference path),
// the gain formula itself, and the post-processing of the chosen path — truncation, shortcutting and corner
// smoothing that never lets the robot box (with its margin) touch an occupied or unknown voxel.
//
// All functions are allocation-free: callers pass output spans and scratch, sized once.
#include <cstddef>
#include <span>

#include <Eigen/Core>

#include "mission/map/queries.hpp"
#include "mission/map/voxel_map.hpp"

namespace ballast::mission {

/// Dynamic time warping distance (Sakoe & Chiba 1978) between two point sequences with the Euclidean point
/// cost: the minimum over monotone alignments of the summed distances of aligned pairs. 0 for two empty
/// sequences, +inf when exactly one is empty. `scratch` must hold at least 2 · (b.size() + 1) values (two
/// rolling rows). O(|a| · |b|).
double dtw_distance(std::span<const Eigen::Vector3d> a, std::span<const Eigen::Vector3d> b, std::span<double> scratch);

/// Points at arc lengths 0, step, 2·step, … along the polyline, and its end point last (so a polyline of length L
/// gives ceil(L / step) + 1 points; a single point or a zero-length polyline gives one). Writes up to out.size()
/// points and returns the number it would write. Precondition: step_m > 0.
std::size_t resample_polyline(std::span<const Eigen::Vector3d> polyline, double step_m, std::span<Eigen::Vector3d> out);

/// Length of a polyline (m).
double polyline_length_m(std::span<const Eigen::Vector3d> polyline);

/// The similarity distance Z(σ, σ_e) of the exploration gain: the DTW distance between σ resampled every
/// `step_m` and the straight reference σ_e of the same length from σ's first point along `direction`, sampled at
/// the same arc lengths, divided by the squared length of σ. The reference is a true line segment (GBPlanner's
/// reference collapsed to σ's first point, which made Z measure the path's spread, not its direction).
/// 0 when σ is shorter than 1 mm or `direction` is (near) zero. `points` needs room for 2·(ceil(L/step)+1)
/// points and `scratch` for 2·(ceil(L/step)+2) values; with less room the path is resampled more coarsely.
double direction_similarity(std::span<const Eigen::Vector3d> sigma, const Eigen::Vector3d& direction, double step_m,
                            std::span<Eigen::Vector3d> points, std::span<double> scratch);

/// Λ_VE(σ) = e^(−ζ·Z) · Σ_j Γ_j · e^(−μ·D_j), with Γ_j the volume gain of the j-th vertex of σ and D_j its
/// distance from the first vertex along σ (m). Preconditions: gains and distances have the same size.
double exploration_gain(std::span<const double> vertex_gains, std::span<const double> distance_along_m,
                        double similarity_z, double zeta, double mu_per_m);

/// The first `max_length_m` of the polyline: its vertices up to that arc length and, if the cut falls inside a
/// segment, the interpolated point (a point on a collision-free segment, hence itself collision-free). Writes up
/// to out.size() points; returns the number of points of the truncated polyline.
std::size_t truncate_polyline(std::span<const Eigen::Vector3d> polyline, double max_length_m,
                              std::span<Eigen::Vector3d> out);

/// Greedy shortcutting: from each kept point, jump to the farthest later point whose straight segment is free for
/// the robot box (segment_collision == kFree, unknown not free). The first and last points are kept; the result
/// visits a subsequence of the input, so it is never longer. Precondition: consecutive input points are joined
/// by free segments. Returns the number of points written (≤ input size; out must hold the input size).
std::size_t shortcut_polyline(const map::VoxelMap& map, const map::RobotBox& robot,
                              std::span<const Eigen::Vector3d> polyline, std::span<Eigen::Vector3d> out);

/// Corner smoothing (one pass of Chaikin's corner cutting, kept only where it is free): each interior corner
/// p_i is replaced by the two points at `cut_fraction` (0 < f ≤ 0.5) of its adjacent segments when the new
/// segments are free for the robot box; otherwise the corner stays. `out` must hold 2 · input size points.
/// Returns the number of points written.
std::size_t smooth_corners(const map::VoxelMap& map, const map::RobotBox& robot,
                           std::span<const Eigen::Vector3d> polyline, double cut_fraction,
                           std::span<Eigen::Vector3d> out);

/// True when every segment of the polyline is free for the robot box (and a single point is).
bool polyline_free(const map::VoxelMap& map, const map::RobotBox& robot, std::span<const Eigen::Vector3d> polyline);

}  // namespace ballast::mission
