#include "mission/explore/global_graph.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "mission/explore/path_ops.hpp"

namespace ballast::mission {
namespace {

Error bad(const char* field, const std::string& rule, double got) {
  return Error{std::string("global_graph.") + field + " must be " + rule + ", got " + std::to_string(got)};
}

bool positive_finite(double v) { return v > 0.0 && std::isfinite(v); }

/// Outcome of one attempt to assemble a route (an edge may have gone stale since it was added).
constexpr RouteStatus kRetry = static_cast<RouteStatus>(255);

}  // namespace

const char* to_string(RouteStatus status) {
  switch (status) {
    case RouteStatus::kOk:
      return "ok";
    case RouteStatus::kEmptyGraph:
      return "empty graph";
    case RouteStatus::kStartNotLinked:
      return "start not linked";
    case RouteStatus::kTargetNotLinked:
      return "target not linked";
    case RouteStatus::kNoFreeTarget:
      return "no free target";
    case RouteStatus::kTooLong:
      return "route too long";
    case RouteStatus::kEdgesStale:
      return "every route found crossed blocked edges";
  }
  return "?";
}

Status validate(const GlobalGraphConfig& c) {
  auto count = [](std::size_t v) { return static_cast<double>(v); };
  if (c.max_vertices < 1 || c.max_vertices > 100000) {
    return bad("max_vertices", "in [1, 100000]", count(c.max_vertices));
  }
  if (c.max_neighbours < 1 || c.max_neighbours > 64)
    return bad("max_neighbours", "in [1, 64]", count(c.max_neighbours));
  if (!positive_finite(c.pose_spacing_m)) return bad("pose_spacing_m", "> 0 and finite", c.pose_spacing_m);
  if (!positive_finite(c.connection_radius_m)) {
    return bad("connection_radius_m", "> 0 and finite", c.connection_radius_m);
  }
  if (!positive_finite(c.endpoint_radius_m)) return bad("endpoint_radius_m", "> 0 and finite", c.endpoint_radius_m);
  if (c.max_endpoint_links < 1) return bad("max_endpoint_links", ">= 1", count(c.max_endpoint_links));
  if (!(c.bare_link_penalty_m >= 0.0 && std::isfinite(c.bare_link_penalty_m))) {
    return bad("bare_link_penalty_m", ">= 0 and finite", c.bare_link_penalty_m);
  }
  if (!(c.bare_link_reach_m >= 0.0 && std::isfinite(c.bare_link_reach_m))) {
    return bad("bare_link_reach_m", ">= 0 and finite", c.bare_link_reach_m);
  }
  if (!positive_finite(c.target_search_step_m)) {
    return bad("target_search_step_m", "> 0 and finite", c.target_search_step_m);
  }
  if (c.max_target_candidates < 1) return bad("max_target_candidates", ">= 1", count(c.max_target_candidates));
  if (c.max_free_targets_tried < 1) return bad("max_free_targets_tried", ">= 1", count(c.max_free_targets_tried));
  if (c.max_route_vertices < 2) return bad("max_route_vertices", ">= 2", count(c.max_route_vertices));
  return {};
}

Result<GlobalGraph> GlobalGraph::create(const GlobalGraphConfig& config, const map::RobotBox& robot) {
  if (Status s = validate(config); !s.ok()) return s.error();
  GlobalGraph g;
  g.config_ = config;
  g.robot_ = robot;
  g.bare_robot_ = robot;
  g.bare_robot_.margin_m = 0.0;
  g.half_margin_robot_ = robot;
  g.half_margin_robot_.margin_m = 0.5 * robot.margin_m;
  g.graph_ = Graph(config.max_vertices, config.max_neighbours);
  g.tree_ = ShortestPathTree(config.max_vertices, config.max_neighbours);
  g.links_.reserve(config.max_vertices);
  g.seeds_.reserve(config.max_endpoint_links);
  g.near_.reserve(config.max_vertices);
  g.ids_.assign(config.max_route_vertices, kNoVertex);
  g.poly_a_.assign(config.max_route_vertices + 2, Eigen::Vector3d::Zero());
  g.poly_b_.assign(config.max_route_vertices + 2, Eigen::Vector3d::Zero());
  g.candidates_.reserve(config.max_target_candidates);
  g.route_.reserve(config.max_route_vertices + 2);
  return g;
}

VertexId GlobalGraph::add_position(const map::VoxelMap& map, const Eigen::Vector3d& p) {
  if (!p.allFinite() || graph_.full()) return kNoVertex;
  if (last_added_ != kNoVertex && (p - graph_.position(last_added_)).norm() < config_.pose_spacing_m) {
    return kNoVertex;
  }
  // Home is kept whatever the map says there (the robot stood there); every other vertex must be free.
  if (!graph_.empty() && map::box_collision(map, p, robot_) != map::CollisionStatus::kFree) return kNoVertex;
  const VertexId v = graph_.add_vertex(p);
  const double radius_sq = config_.connection_radius_m * config_.connection_radius_m;
  near_.clear();
  for (std::size_t k = 0; k + 1 < graph_.size(); ++k) {
    const auto w = static_cast<VertexId>(k);
    const double d_sq = (graph_.position(w) - p).squaredNorm();
    // The previous vertex is always a candidate: the robot flew from there.
    if (d_sq <= radius_sq || w == last_added_) near_.push_back({d_sq, w});
  }
  std::sort(near_.begin(), near_.end(), [this](const Link& a, const Link& b) {
    const bool a_prev = a.vertex == last_added_, b_prev = b.vertex == last_added_;
    if (a_prev != b_prev) return a_prev;
    return a.distance_m < b.distance_m || (a.distance_m == b.distance_m && a.vertex < b.vertex);
  });
  for (const Link& n : near_) {
    if (!graph_.has_free_slot(v)) break;
    if (!graph_.has_free_slot(n.vertex)) continue;
    if (map::segment_collision(map, graph_.position(n.vertex), p, robot_) == map::CollisionStatus::kFree) {
      graph_.add_edge(n.vertex, v, std::sqrt(n.distance_m));
    }
  }
  last_added_ = v;
  return v;
}

std::size_t GlobalGraph::add_path(const map::VoxelMap& map, std::span<const Waypoint> path) {
  std::size_t added = 0;
  auto add = [&](const Eigen::Vector3d& p) { added += add_position(map, p) != kNoVertex ? 1U : 0U; };
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (i > 0) {
      const Eigen::Vector3d a = path[i - 1].position_enu_m;
      const Eigen::Vector3d d = path[i].position_enu_m - a;
      const double len = d.norm();
      for (double s = config_.pose_spacing_m; s < len; s += config_.pose_spacing_m) add(a + d * (s / len));
    }
    add(path[i].position_enu_m);
  }
  return added;
}

std::size_t GlobalGraph::link(const map::VoxelMap& map, const Eigen::Vector3d& p, bool reached_only) {
  near_.clear();
  const double radius_sq = config_.endpoint_radius_m * config_.endpoint_radius_m;
  for (std::size_t k = 0; k < graph_.size(); ++k) {
    const auto w = static_cast<VertexId>(k);
    if (reached_only && !tree_.reached(w)) continue;
    const double d_sq = (graph_.position(w) - p).squaredNorm();
    if (d_sq > radius_sq) continue;
    // Ordered by the best total a link could give: the straight length, plus the route to the vertex at the target.
    const double d = std::sqrt(d_sq);
    near_.push_back({reached_only ? tree_.distance_m(w) + d : d, w});
  }
  std::sort(near_.begin(), near_.end(), [](const Link& a, const Link& b) {
    return a.distance_m < b.distance_m || (a.distance_m == b.distance_m && a.vertex < b.vertex);
  });
  links_.clear();
  const std::size_t tries = std::min(near_.size(), config_.max_endpoint_links);
  auto try_links = [&](const map::RobotBox& box) {
    for (std::size_t k = 0; k < tries; ++k) {
      const Link& n = near_[k];
      if (map::segment_collision(map, p, graph_.position(n.vertex), box) == map::CollisionStatus::kFree) {
        links_.push_back(n);
        if (reached_only) break;  // candidates are in order of their total: the first free one is the best
      }
    }
  };
  try_links(robot_);
  if (!reached_only) {
    // The robot may stand closer to a surface than its margin (tracking error, or what the map learnt in flight
    // about the structure it stopped by): it may leave along a segment free for the bare box within
    // bare_link_reach_m of it and for the box with its margin beyond (bare_stage_ 1: half the margin beyond; 2:
    // the bare box all along). Those links join the search at bare_link_penalty_m more, so they are taken only
    // when the full-margin links lead nowhere useful — e.g. to the few vertices added where it stopped, whose
    // edges the updated map blocks. Targets are always held to the full margin.
    const std::size_t full = links_.size();
    for (std::size_t k = 0; k < tries; ++k) {
      const Link& n = near_[k];
      const bool linked = std::any_of(links_.begin(), links_.begin() + static_cast<std::ptrdiff_t>(full),
                                      [&n](const Link& l) { return l.vertex == n.vertex; });
      if (linked) continue;
      const Eigen::Vector3d& to = graph_.position(n.vertex);
      if (map::segment_collision(map, p, to, bare_robot_) != map::CollisionStatus::kFree) continue;
      const double length_m = (to - p).norm();
      if (bare_stage_ < 2 && config_.bare_link_reach_m > 0.0 && length_m > config_.bare_link_reach_m) {
        const Eigen::Vector3d beyond = p + (to - p) * (config_.bare_link_reach_m / length_m);
        const map::RobotBox& box = bare_stage_ == 0 ? robot_ : half_margin_robot_;
        if (map::segment_collision(map, beyond, to, box) != map::CollisionStatus::kFree) {
          bare_link_held_back_ = true;  // the next stage may take it
          continue;
        }
      }
      links_.push_back({n.distance_m + config_.bare_link_penalty_m, n.vertex});
    }
  }
  return links_.size();
}

bool GlobalGraph::search_from(const map::VoxelMap& map, const Eigen::Vector3d& from) {
  link(map, from, false);
  seeds_.clear();
  for (const Link& l : links_) {
    if (seeds_.size() == seeds_.capacity()) break;
    seeds_.push_back({l.vertex, l.distance_m});
  }
  tree_.run(graph_, seeds_);
  return !seeds_.empty();
}

VertexId GlobalGraph::best_exit(const map::VoxelMap& map, const Eigen::Vector3d& target, double* total_m) {
  if (link(map, target, true) == 0) return kNoVertex;
  *total_m = links_[0].distance_m;
  return links_[0].vertex;
}

RouteStatus GlobalGraph::build_route(const map::VoxelMap& map, const Eigen::Vector3d& from, VertexId exit,
                                     const Eigen::Vector3d& target) {
  std::size_t m = 0;
  poly_a_[m++] = from;
  if (exit != kNoVertex) {
    const std::size_t n = tree_.path_to(exit, ids_);
    if (n > ids_.size()) return RouteStatus::kTooLong;
    // Edges were free when added; check them against today's map and drop every stale one on the route at
    // once (one re-search per route, not per edge: a compartment mapped in finer detail since can leave
    // many edges stale).
    bool stale = false;
    for (std::size_t j = 1; j < n; ++j) {
      if (map::segment_collision(map, graph_.position(ids_[j - 1]), graph_.position(ids_[j]), robot_) !=
          map::CollisionStatus::kFree) {
        graph_.remove_edge(ids_[j - 1], ids_[j]);
        ++edges_invalidated_;
        stale = true;
      }
    }
    if (stale) return kRetry;
    for (std::size_t j = 0; j < n; ++j) poly_a_[m++] = graph_.position(ids_[j]);
  }
  poly_a_[m++] = target;
  m = shortcut_polyline(map, robot_, {poly_a_.data(), m}, poly_b_);
  route_.clear();
  for (std::size_t j = 0; j < m; ++j) {
    Waypoint w;
    w.position_enu_m = poly_b_[j];
    w.yaw_mode = YawMode::kAlongPath;
    if (j + 1 < m) {
      const Eigen::Vector3d d = poly_b_[j + 1] - poly_b_[j];
      w.yaw_rad = std::atan2(d.y(), d.x());
    } else if (j > 0) {
      w.yaw_rad = route_[j - 1].yaw_rad;
    }
    w.stop = j + 1 == m;
    route_.push_back(w);
  }
  route_length_m_ = polyline_length_m({poly_b_.data(), m});
  return RouteStatus::kOk;
}

RouteStatus GlobalGraph::finish(const map::VoxelMap& map, const Eigen::Vector3d& from, const Eigen::Vector3d& target) {
  for (std::size_t attempt = 0; attempt <= config_.max_revalidations; ++attempt) {
    if (!search_from(map, from)) return RouteStatus::kStartNotLinked;
    double total_m = 0.0;
    const VertexId exit = best_exit(map, target, &total_m);
    if (exit == kNoVertex) return RouteStatus::kTargetNotLinked;
    const RouteStatus s = build_route(map, from, exit, target);
    if (s != kRetry) return s;
  }
  return RouteStatus::kEdgesStale;
}

bool GlobalGraph::fallback_may_help(RouteStatus status) {
  // Not for an empty graph or a box without a free point; for the rest, a route out by another link may exist
  // (also where the margin's detour grew too long, or crossed edges the map now blocks).
  return status != RouteStatus::kOk && status != RouteStatus::kEmptyGraph && status != RouteStatus::kNoFreeTarget;
}

template <class Search>
RouteStatus GlobalGraph::with_bare_fallbacks(Search&& search) {
  bare_link_held_back_ = false;
  RouteStatus s = search();
  // Nothing leaves with the margin beyond bare_link_reach_m: with half of it beyond, then (the last resort) links
  // free for the bare box all along — each only when the stage before held a bare link back (else the search
  // would be the same one again).
  for (int stage = 1; stage <= 2 && bare_link_held_back_ && fallback_may_help(s); ++stage) {
    bare_stage_ = stage;
    bare_link_held_back_ = false;
    s = search();
    if (s == RouteStatus::kOk) ++(stage == 1 ? half_margin_routes_ : whole_bare_routes_);
  }
  bare_stage_ = 0;
  return s;
}

RouteStatus GlobalGraph::plan_to_point(const map::VoxelMap& map, const Eigen::Vector3d& from,
                                       const Eigen::Vector3d& target) {
  return with_bare_fallbacks([&] { return point_route(map, from, target); });
}

RouteStatus GlobalGraph::point_route(const map::VoxelMap& map, const Eigen::Vector3d& from,
                                     const Eigen::Vector3d& target) {
  route_.clear();
  route_length_m_ = 0.0;
  if (graph_.empty()) return RouteStatus::kEmptyGraph;
  // A free straight segment is the shortest route there is.
  if ((target - from).norm() <= config_.endpoint_radius_m &&
      map::segment_collision(map, from, target, robot_) == map::CollisionStatus::kFree) {
    return build_route(map, from, kNoVertex, target);
  }
  return finish(map, from, target);
}

RouteStatus GlobalGraph::plan_home(const map::VoxelMap& map, const Eigen::Vector3d& from) {
  if (graph_.empty()) return RouteStatus::kEmptyGraph;
  return plan_to_point(map, from, home());
}

double GlobalGraph::distance_home_m(const map::VoxelMap& map, const Eigen::Vector3d& from) {
  return plan_home(map, from) == RouteStatus::kOk ? route_length_m_ : std::numeric_limits<double>::infinity();
}

RouteStatus GlobalGraph::plan_to_box(const map::VoxelMap& map, const Eigen::Vector3d& from, const map::Aabb& box_world,
                                     double max_height_m) {
  return with_bare_fallbacks([&] { return box_route(map, from, box_world, max_height_m); });
}

RouteStatus GlobalGraph::box_route(const map::VoxelMap& map, const Eigen::Vector3d& from, const map::Aabb& box_world,
                                   double max_height_m) {
  route_.clear();
  route_length_m_ = 0.0;
  if (graph_.empty()) return RouteStatus::kEmptyGraph;
  const map::Aabb lattice = map.grid().bounds();
  const Eigen::Vector3d h = robot_.half_extents_m();
  map::Aabb box = box_world;
  box.max_m.z() = std::min(box.max_m.z(), max_height_m);
  box.min_m = box.min_m.cwiseMax(lattice.min_m + h);
  box.max_m = box.max_m.cwiseMin(lattice.max_m - h);
  if (!box.valid()) return RouteStatus::kNoFreeTarget;
  const Eigen::Vector3d centre = 0.5 * (box.min_m + box.max_m);
  if (map::box_collision(map, centre, robot_) == map::CollisionStatus::kFree) {
    const RouteStatus s = point_route(map, from, centre);
    if (s == RouteStatus::kOk || s == RouteStatus::kStartNotLinked) return s;
  }
  // Free lattice points of the box, nearest to the centre first.
  double step = config_.target_search_step_m;
  auto counts = [&](double st) {
    const Eigen::Vector3d size = box.size_m();
    return Eigen::Vector3i(static_cast<int>(std::floor(size.x() / st)) + 1,
                           static_cast<int>(std::floor(size.y() / st)) + 1,
                           static_cast<int>(std::floor(size.z() / st)) + 1);
  };
  Eigen::Vector3i n = counts(step);
  while (static_cast<std::size_t>(n.x()) * static_cast<std::size_t>(n.y()) * static_cast<std::size_t>(n.z()) >
         config_.max_target_candidates) {
    step *= 1.25;
    n = counts(step);
  }
  auto point_of = [&](VertexId index) {
    const int i = index % n.x();
    const int j = (index / n.x()) % n.y();
    const int k = index / (n.x() * n.y());
    // Centred in the box: the lattice spans (n − 1)·step, the slack split on both sides.
    const Eigen::Vector3d slack = box.size_m() - step * (n.cast<double>() - Eigen::Vector3d::Ones());
    return Eigen::Vector3d(box.min_m + 0.5 * slack + step * Eigen::Vector3d(i, j, k));
  };
  candidates_.clear();
  const int total = n.x() * n.y() * n.z();
  for (int index = 0; index < total; ++index) {
    candidates_.push_back({(point_of(index) - centre).squaredNorm(), index});
  }
  std::sort(candidates_.begin(), candidates_.end(), [](const Link& a, const Link& b) {
    return a.distance_m < b.distance_m || (a.distance_m == b.distance_m && a.vertex < b.vertex);
  });
  if (!search_from(map, from)) return RouteStatus::kStartNotLinked;
  std::size_t tried = 0;
  for (const Link& c : candidates_) {
    const Eigen::Vector3d p = point_of(c.vertex);
    if (map::box_collision(map, p, robot_) != map::CollisionStatus::kFree) continue;
    if (++tried > config_.max_free_targets_tried) break;
    double total_m = 0.0;
    if (best_exit(map, p, &total_m) == kNoVertex) continue;
    const RouteStatus s = finish(map, from, p);
    if (s == RouteStatus::kOk) return s;
    if (!search_from(map, from)) return RouteStatus::kStartNotLinked;
  }
  return tried == 0 ? RouteStatus::kNoFreeTarget : RouteStatus::kTargetNotLinked;
}

HomingDecision homing_check(double distance_home_m, double nominal_speed_mps, double remaining_endurance_s,
                            double margin_s) {
  HomingDecision d;
  d.time_home_s = std::isfinite(distance_home_m) && nominal_speed_mps > 0.0 ? distance_home_m / nominal_speed_mps
                                                                            : std::numeric_limits<double>::infinity();
  d.time_available_s = remaining_endurance_s - margin_s;
  d.return_now = !(d.time_available_s >= d.time_home_s);
  return d;
}

}  // namespace ballast::mission
