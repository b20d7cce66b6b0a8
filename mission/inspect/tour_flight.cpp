#include "mission/inspect/tour_flight.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/geometry.hpp"

namespace ballast::mission {
namespace {

// guidance's own thresholds (path_follower.cpp): a near-reversal stays a sharp corner, and so does an arc that
// would be flown below 0.1 m/s.
constexpr double kMaxBlendTurnRad = 170.0 * std::numbers::pi / 180.0;
constexpr double kMinArcSpeedMps = 0.1;

bool has_yaw(const TourNodes& nodes, tsp::Node n) { return !std::isnan(nodes.yaws_rad[static_cast<std::size_t>(n)]); }

// One leg as compute_gvi_path builds it: capped so the turn from a's heading to b's is done on arrival, or a
// stop at b (uncapped) when that cap would be below the fly-through speed or the leg leaves the robot.
struct Leg {
  double distance_m = 0.0;
  double cap_mps = 0.0;
  double turn_rad = 0.0;
  bool stop = false;  // b is a stop
};

Leg leg_of(const TourFlightModel& model, const TourNodes& nodes, tsp::Node a, tsp::Node b) {
  Leg leg;
  leg.distance_m = (*nodes.distances_m)(static_cast<std::size_t>(a), static_cast<std::size_t>(b));
  const double v_nominal = model.guidance.nominal_speed_mps;
  leg.cap_mps = v_nominal;
  if (!has_yaw(nodes, a) || !has_yaw(nodes, b)) {
    leg.stop = true;  // from the robot: its heading is not the plan's
    return leg;
  }
  leg.turn_rad = std::abs(
      wrap_angle_rad(nodes.yaws_rad[static_cast<std::size_t>(b)] - nodes.yaws_rad[static_cast<std::size_t>(a)]));
  const double v = leg.turn_rad > 1e-9 ? leg.distance_m * model.yaw_rate_radps / leg.turn_rad : v_nominal;
  if (v < model.min_fly_through_mps) {
    leg.stop = true;
  } else {
    leg.cap_mps = std::min(v, v_nominal);
  }
  return leg;
}

// The speed guidance allows at a viewpoint flown through between chords `in` and `out` (unit directions and
// lengths; PathFollower::speed_limit_at with the chords as its segments).
double corner_speed_mps(const TourFlightModel& model, const Eigen::Vector3d& t_in, double l_in,
                        const Eigen::Vector3d& t_out, double l_out, double cap_in_mps, double cap_out_mps) {
  const GuidanceConfig& g = model.guidance;
  double limit = std::min(cap_in_mps, cap_out_mps);
  if (l_in <= 1e-6 || l_out <= 1e-6) return limit;
  const double cos_turn = std::clamp(t_in.dot(t_out), -1.0, 1.0);
  const double turn = std::acos(cos_turn);
  if (turn < 1e-3) return limit;
  if (g.corner_blend_m > 0.0 && g.max_lateral_accel_mps2 > 0.0 && turn <= kMaxBlendTurnRad) {
    const double b_m =
        std::min({g.corner_blend_m, 0.5 * l_in, 0.5 * l_out, g.corner_blend_tolerance_m / std::tan(0.25 * turn)});
    const double tan_half = std::tan(0.5 * turn);
    const double in_space = std::sqrt(g.max_lateral_accel_mps2 * b_m / tan_half);  // √(a·R)
    const double arc = g.arc_speed_in_space ? in_space : in_space / (0.5 * turn / tan_half);
    const double v = std::min(limit, arc);
    if (b_m > 0.0 && v >= kMinArcSpeedMps) return v;
  }
  limit *= std::pow(std::max(0.0, cos_turn), g.corner_sharpness);
  const double half = 0.5 * turn;
  if (g.max_lateral_accel_mps2 > 0.0 && half > 1e-6) {
    const double radius_m = 0.5 * std::min(l_in, l_out) / std::tan(std::min(half, 1.5));
    limit = std::min(limit, std::sqrt(g.max_lateral_accel_mps2 * radius_m));
  }
  return limit;
}

// Time over distance d from speed vs to ve at acceleration a, never above cap (vs, ve ≤ cap and reachable).
double profile_s(double d_m, double vs, double ve, double cap, double a) {
  if (!(d_m > 1e-9)) return 0.0;
  double peak = std::min(cap, std::sqrt(a * d_m + 0.5 * (vs * vs + ve * ve)));
  peak = std::max({peak, vs, ve, 1e-6});
  const double accel_m = (peak * peak - vs * vs) / (2.0 * a);
  const double brake_m = (peak * peak - ve * ve) / (2.0 * a);
  const double cruise_m = std::max(0.0, d_m - accel_m - brake_m);
  return (peak - vs) / a + (peak - ve) / a + cruise_m / peak;
}

// A leg's time with its end speeds: a stop at its end also waits for the heading (guidance turns at its own
// rate from the leg's start).
double leg_time_s(const TourFlightModel& model, const Leg& leg, double vs, double ve) {
  const double t = profile_s(leg.distance_m, vs, ve, leg.cap_mps, model.guidance.max_accel_mps2);
  if (leg.stop && leg.turn_rad > 0.0) return std::max(t, leg.turn_rad / model.guidance.max_yaw_rate_radps);
  return t;
}

// Every pair's leg and chord, computed once: the search prices many moves over the same pairs.
class PairTable {
 public:
  PairTable(const TourFlightModel& model, const TourNodes& nodes) : n_(nodes.positions_m.size()) {
    legs_.resize(n_ * n_);
    chords_.resize(n_ * n_);
    lengths_.resize(n_ * n_);
    for (std::size_t a = 0; a < n_; ++a) {
      for (std::size_t b = 0; b < n_; ++b) {
        if (a == b) continue;
        legs_[a * n_ + b] = leg_of(model, nodes, static_cast<tsp::Node>(a), static_cast<tsp::Node>(b));
        const Eigen::Vector3d d = nodes.positions_m[b] - nodes.positions_m[a];
        lengths_[a * n_ + b] = d.norm();
        chords_[a * n_ + b] =
            lengths_[a * n_ + b] > 1e-9 ? Eigen::Vector3d(d / lengths_[a * n_ + b]) : Eigen::Vector3d::Zero();
      }
    }
  }
  [[nodiscard]] const Leg& leg(tsp::Node a, tsp::Node b) const { return legs_[index(a, b)]; }
  [[nodiscard]] const Eigen::Vector3d& chord(tsp::Node a, tsp::Node b) const { return chords_[index(a, b)]; }
  [[nodiscard]] double length(tsp::Node a, tsp::Node b) const { return lengths_[index(a, b)]; }

 private:
  [[nodiscard]] std::size_t index(tsp::Node a, tsp::Node b) const {
    return static_cast<std::size_t>(a) * n_ + static_cast<std::size_t>(b);
  }
  std::size_t n_;
  std::vector<Leg> legs_;
  std::vector<Eigen::Vector3d> chords_;
  std::vector<double> lengths_;
};

// The local model over one sequence (anything with size() and operator[] giving nodes): the speed at each
// position from its own corner only, and each leg's time from the speeds at its two ends (made reachable within
// the leg).
class LocalModel {
 public:
  LocalModel(const TourFlightModel& model, const PairTable& pairs) : model_(model), pairs_(pairs) {}

  // Speed at position p of seq (0 at the start, the end and every stop).
  template <class Seq>
  [[nodiscard]] double node_speed(const Seq& seq, std::size_t p) const {
    if (p == 0 || p + 1 >= seq.size()) return 0.0;
    const tsp::Node a = seq[p - 1];
    const tsp::Node b = seq[p];
    const tsp::Node c = seq[p + 1];
    const Leg& in = pairs_.leg(a, b);
    if (in.stop) return 0.0;
    const Leg& out = pairs_.leg(b, c);
    return corner_speed_mps(model_, pairs_.chord(a, b), pairs_.length(a, b), pairs_.chord(b, c), pairs_.length(b, c),
                            in.cap_mps, out.cap_mps);
  }

  // Leg t (seq[t] → seq[t + 1]) with the speeds at its ends.
  template <class Seq>
  [[nodiscard]] double leg_s(const Seq& seq, std::size_t t, double vs, double ve) const {
    const Leg& leg = pairs_.leg(seq[t], seq[t + 1]);
    const double a = model_.guidance.max_accel_mps2;
    vs = std::min(vs, std::sqrt(ve * ve + 2.0 * a * leg.distance_m));
    ve = std::min(ve, std::sqrt(vs * vs + 2.0 * a * leg.distance_m));
    return leg_time_s(model_, leg, vs, ve);
  }

 private:
  const TourFlightModel& model_;
  const PairTable& pairs_;
};

// The order with order[i..j] reversed, without building it.
struct Reversed {
  const std::vector<tsp::Node>& order;
  std::size_t i, j;
  [[nodiscard]] std::size_t size() const { return order.size(); }
  tsp::Node operator[](std::size_t p) const { return p >= i && p <= j ? order[i + j - p] : order[p]; }
};

// The order with order[s..e] moved to just after order[q] (q outside [s − 1, e]), maybe reversed.
struct Moved {
  const std::vector<tsp::Node>& order;
  std::size_t s, e, q;
  bool reversed;
  [[nodiscard]] std::size_t size() const { return order.size(); }
  tsp::Node operator[](std::size_t p) const {
    const std::size_t len = e - s + 1;
    if (q > e) {
      if (p < s || p > q) return order[p];
      if (p <= q - len) return order[p + len];  // the stretch between, moved up
      const std::size_t k = p - (q - len + 1);  // k-th of the moved stretch
      return order[reversed ? e - k : s + k];
    }
    if (p <= q || p > e) return order[p];
    if (p <= q + len) {
      const std::size_t k = p - (q + 1);
      return order[reversed ? e - k : s + k];
    }
    return order[p - len];  // the stretch between, moved down
  }
};

}  // namespace

namespace {

double whole_tour_s(const TourFlightModel& model, const PairTable& pairs, std::span<const tsp::Node> order) {
  const std::size_t m = order.size();
  if (m < 2) return 0.0;
  const LocalModel local(model, pairs);
  std::vector<double> w(m, 0.0);
  for (std::size_t p = 0; p < m; ++p) w[p] = local.node_speed(order, p);
  const double a = model.guidance.max_accel_mps2;
  for (std::size_t t = m - 1; t-- > 0;) {
    const double d = pairs.leg(order[t], order[t + 1]).distance_m;
    w[t] = std::min(w[t], std::sqrt(w[t + 1] * w[t + 1] + 2.0 * a * d));
  }
  for (std::size_t t = 0; t + 1 < m; ++t) {
    const double d = pairs.leg(order[t], order[t + 1]).distance_m;
    w[t + 1] = std::min(w[t + 1], std::sqrt(w[t] * w[t] + 2.0 * a * d));
  }
  double total = 0.0;
  for (std::size_t t = 0; t + 1 < m; ++t) total += leg_time_s(model, pairs.leg(order[t], order[t + 1]), w[t], w[t + 1]);
  return total;
}

// Each node's nearest others by distance (ties to the lower index), among `candidates`.
std::vector<tsp::Node> nearest(const TourNodes& nodes, tsp::Node a, std::span<const tsp::Node> candidates,
                               std::size_t k) {
  std::vector<tsp::Node> others;
  for (const tsp::Node b : candidates) {
    if (b != a) others.push_back(b);
  }
  const auto closer = [&](tsp::Node x, tsp::Node y) {
    const double dx = (*nodes.distances_m)(static_cast<std::size_t>(a), static_cast<std::size_t>(x));
    const double dy = (*nodes.distances_m)(static_cast<std::size_t>(a), static_cast<std::size_t>(y));
    return dx != dy ? dx < dy : x < y;
  };
  const std::size_t keep = std::min(k, others.size());
  std::partial_sort(others.begin(), others.begin() + static_cast<std::ptrdiff_t>(keep), others.end(), closer);
  others.resize(keep);
  return others;
}

}  // namespace

double tour_flight_time_s(const TourFlightModel& model, const TourNodes& nodes, std::span<const tsp::Node> order) {
  const PairTable pairs(model, nodes);
  return whole_tour_s(model, pairs, order);
}

TourRefineStats refine_tour(const TourFlightModel& model, const TourNodes& nodes, std::vector<tsp::Node>& order,
                            std::int32_t max_passes, std::int32_t neighbours) {
  TourRefineStats stats;
  const PairTable pairs(model, nodes);
  stats.before_s = whole_tour_s(model, pairs, order);
  stats.after_s = stats.before_s;
  const std::size_t m = order.size();
  const std::size_t n = nodes.positions_m.size();
  if (m < 4 || max_passes <= 0 || neighbours <= 0) return stats;
  const std::vector<tsp::Node> given = order;

  // Each viewpoint's nearest others, and the robot's nearest viewpoints (for moves that change the first leg);
  // the robot's node is never moved: it stays first.
  const auto k = static_cast<std::size_t>(neighbours);
  const std::span<const tsp::Node> viewpoints(order.data() + 1, m - 1);
  std::vector<std::vector<tsp::Node>> near(n);
  for (std::size_t p = 0; p < m; ++p)
    near[static_cast<std::size_t>(order[p])] = nearest(nodes, order[p], viewpoints, k);

  const LocalModel local(model, pairs);
  std::vector<std::size_t> pos(n, 0);
  const auto index = [&]() {
    for (std::size_t p = 0; p < m; ++p) pos[static_cast<std::size_t>(order[p])] = p;
  };
  index();
  std::vector<std::uint32_t> leg_mark(m, 0);
  std::vector<std::uint32_t> speed_mark(m, 0);
  std::vector<double> speed(m, 0.0);
  std::uint32_t stamp = 0;
  std::vector<std::size_t> legs;
  std::vector<std::size_t> old_positions;
  std::vector<std::size_t> new_positions;

  // Σ of the legs of `seq` within two positions of a changed position (each position's speed computed once).
  // A leg whose four nodes (the corners at its ends need their neighbours) all kept their neighbours is the same
  // leg, the same way round, in both sequences, so old and new differ only in these.
  const auto affected_s = [&](const auto& seq, std::span<const std::size_t> positions) {
    ++stamp;
    legs.clear();
    for (const std::size_t p : positions) {
      const std::size_t lo = p >= 2 ? p - 2 : 0;
      const std::size_t hi = std::min(p + 1, m - 2);
      for (std::size_t t = lo; t <= hi; ++t) {
        if (leg_mark[t] != stamp) {
          leg_mark[t] = stamp;
          legs.push_back(t);
        }
      }
    }
    const auto speed_at = [&](std::size_t p) {
      if (speed_mark[p] != stamp) {
        speed_mark[p] = stamp;
        speed[p] = local.node_speed(seq, p);
      }
      return speed[p];
    };
    double total = 0.0;
    for (const std::size_t t : legs) total += local.leg_s(seq, t, speed_at(t), speed_at(t + 1));
    return total;
  };
  const auto delta_s = [&](const auto& candidate) {
    return affected_s(candidate, new_positions) - affected_s(order, old_positions);
  };
  constexpr double kGainS = 1e-6;

  for (std::int32_t pass = 0; pass < max_passes; ++pass) {
    ++stats.passes;
    bool improved = false;
    // 2-opt: reverse order[i..j]; the new leg order[i-1] → order[j] joins a node to one of its nearest, or the
    // stretch runs to the open end.
    for (std::size_t i = 1; i + 1 < m; ++i) {
      const tsp::Node a = order[i - 1];
      const auto try_end = [&](std::size_t j) {
        old_positions.clear();
        for (std::size_t p = i - 1; p <= std::min(j + 1, m - 1); ++p) old_positions.push_back(p);
        new_positions = old_positions;  // every node of the stretch has its neighbours swapped
        if (delta_s(Reversed{order, i, j}) >= -kGainS) return false;
        std::reverse(order.begin() + static_cast<std::ptrdiff_t>(i),
                     order.begin() + static_cast<std::ptrdiff_t>(j) + 1);
        index();
        ++stats.moves;
        return true;
      };
      bool moved = false;
      for (const tsp::Node b : near[static_cast<std::size_t>(a)]) {
        const std::size_t j = pos[static_cast<std::size_t>(b)];
        if (j > i && try_end(j)) {
          moved = true;
          break;
        }
      }
      if (!moved) moved = try_end(m - 1);
      improved = improved || moved;
    }
    // Or-opt: move order[s..e] (1–3 viewpoints) to just after position q, as it is or reversed.
    for (std::size_t s = 1; s < m; ++s) {
      bool moved = false;
      for (std::size_t len = 1; len <= 3 && s + len <= m && !moved; ++len) {
        const std::size_t e = s + len - 1;
        for (const tsp::Node end_node : {order[s], order[e]}) {
          for (const tsp::Node b : near[static_cast<std::size_t>(end_node)]) {
            const std::size_t pb = pos[static_cast<std::size_t>(b)];
            for (std::size_t qi = 0; qi < 2 && !moved; ++qi) {
              if (qi == 1 && pb == 0) continue;
              const std::size_t q = qi == 0 ? pb : pb - 1;  // after b, or just before it
              if (q + 1 >= s && q <= e) continue;           // inside or just before the stretch: no move
              // The positions whose neighbours change, before and after the move.
              old_positions.assign({s - 1, e + 1, q, q + 1});
              for (std::size_t p = s; p <= e; ++p) old_positions.push_back(p);
              new_positions.clear();
              if (q > e) {
                new_positions.assign({s - 1, s, q - len, q + 1});
                for (std::size_t p = q - len + 1; p <= q; ++p) new_positions.push_back(p);
              } else {
                new_positions.assign({q, q + len + 1, e, e + 1});
                for (std::size_t p = q + 1; p <= q + len; ++p) new_positions.push_back(p);
              }
              const auto clip = [&](std::vector<std::size_t>& v) {
                v.erase(std::remove_if(v.begin(), v.end(), [&](std::size_t p) { return p >= m; }), v.end());
              };
              clip(old_positions);
              clip(new_positions);
              for (const bool reversed : {false, true}) {
                if (reversed && len == 1) continue;
                const Moved candidate{order, s, e, q, reversed};
                if (delta_s(candidate) >= -kGainS) continue;
                std::vector<tsp::Node> next(m);
                for (std::size_t p = 0; p < m; ++p) next[p] = candidate[p];
                order.swap(next);
                index();
                ++stats.moves;
                moved = true;
                break;
              }
            }
            if (moved) break;
          }
          if (moved) break;
        }
      }
      improved = improved || moved;
    }
    if (!improved) break;
  }
  stats.after_s = whole_tour_s(model, pairs, order);
  if (!(stats.after_s < stats.before_s)) {
    order = given;  // the whole tour's time decides: the legs' prices missed a braking run they share
    stats.after_s = stats.before_s;
  }
  return stats;
}

}  // namespace ballast::mission
