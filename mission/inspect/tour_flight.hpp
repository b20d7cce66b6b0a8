#pragma once
// How long guidance takes to fly a GVI tour, and a local search on the visiting order by that time (line 12,
// after the TSP).
//
// The TSP orders the viewpoints by a pair cost — the longer of a leg's distance at cruise speed and its turn at
// the yaw rate — but guidance (mission/guidance) brakes for every corner by its angle: viewpoints scattered in
// 3-D turn sharply at nearly every one, so a short leg is flown almost rest to rest and a GVI flight takes about
// twice the TSP's estimate (docs/planning.md, "Why a GVI flight takes twice the TSP's estimate"). The model here
// flies the tour the way compute_gvi_path and guidance will: each leg capped so its turn ends on arrival (a stop
// where that cap would be below the fly-through speed), each viewpoint passed at the speed guidance's corner arc
// (or its sharp-corner rule) allows for the angle between the chords in and out, accelerating and braking at
// guidance's limit. The refinement (2-opt and Or-opt moves on the open path) minimises that time; the TSP's
// order is the start and is kept when nothing shortens it.
//
// Pure computation; the model reads only positions, headings and the pair distances.
#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "mission/guidance/path_follower.hpp"
#include "mission/tsp/cost_matrix.hpp"

namespace ballast::mission {

/// What the model needs of guidance and of the path builder.
struct TourFlightModel {
  GuidanceConfig guidance;            ///< the guidance that flies the tour (speed, accelerations, corner arcs)
  double yaw_rate_radps = 0.7;        ///< > 0: the legs' turn rate (GviConfig::yaw_rate_radps)
  double min_fly_through_mps = 0.25;  ///< > 0: a leg capped below this ends in a stop (compute_gvi_path)
};

/// The tour's nodes, indexed like VisitOrder::selected: node 0 the robot (its heading free), then viewpoints.
struct TourNodes {
  std::span<const Eigen::Vector3d> positions_m;
  std::span<const double> yaws_rad;                  ///< NaN = no heading (the robot)
  const tsp::RealCostMatrix* distances_m = nullptr;  ///< shortest-path lengths between the nodes
};

/// The model's flying time (s) of the open path `order` (order[0] first, from rest, to a stop at the end):
/// corner speeds propagated forward and backward at guidance's acceleration across the whole tour.
[[nodiscard]] double tour_flight_time_s(const TourFlightModel& model, const TourNodes& nodes,
                                        std::span<const tsp::Node> order);

struct TourRefineStats {
  double before_s = 0.0;    ///< tour_flight_time_s of the order given
  double after_s = 0.0;     ///< ... of the order returned (≤ before_s)
  std::int32_t passes = 0;  ///< sweeps over every move
  std::int32_t moves = 0;   ///< improving moves applied
};

/// Shortens `order`'s modelled flight: first-improvement 2-opt (reversal of a stretch) and Or-opt (a stretch of
/// 1–3 viewpoints moved elsewhere, either way round) among each node's `neighbours` nearest, until a sweep finds
/// nothing or `max_passes` sweeps. The search prices a move by the legs it changes (each leg's time from the
/// corner speeds at its two ends); the whole-tour time decides at the end: the order given is kept unless the
/// refined one is faster. order[0] stays first. Deterministic.
TourRefineStats refine_tour(const TourFlightModel& model, const TourNodes& nodes, std::vector<tsp::Node>& order,
                            std::int32_t max_passes = 20, std::int32_t neighbours = 10);

}  // namespace ballast::mission
