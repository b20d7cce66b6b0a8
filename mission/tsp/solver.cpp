#include "mission/tsp/solver.hpp"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <type_traits>
#include <utility>

namespace ballast::mission::tsp {
namespace {

// SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators", 2014): tiny and
// fast, and — unlike std::uniform_int_distribution — the same sequence on every standard library, so a
// seed names the same tour everywhere.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30U)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27U)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31U);
  }
  /// Uniform in [0, bound) for bound > 0 (modulo bias < bound / 2^53, irrelevant here).
  int below(int bound) {
    assert(bound > 0);
    return static_cast<int>((next() >> 11U) % static_cast<std::uint64_t>(bound));
  }

 private:
  std::uint64_t state_;
};

template <class Cost>
double as_double(Cost c) {
  return static_cast<double>(c);
}

// The search state: the tour as an array with node → position index, candidate lists, the don't-look
// queue and (for asymmetric matrices) prefix sums of the tour's forward and backward edge costs, which
// price a segment reversal in O(1).
template <class Cost>
class Search {
 public:
  Search(const CostMatrix<Cost>& costs, const SolverOptions& options, const Budget& budget)
      : n_(static_cast<int>(costs.size())),
        m_(costs.row(0)),
        symmetric_(costs.is_symmetric()),
        options_(options),
        budget_(budget),
        rng_(options.seed) {
    start_ns_ = now();
    k_ = std::clamp(options.neighbours, 1, n_ - 1);
    eps_ = tolerance();
    build_neighbours();
    const auto size = static_cast<std::size_t>(n_);
    tour_.resize(size);
    pos_.resize(size);
    best_.resize(size);
    buffer_.resize(size);
    queue_.resize(size);
    queued_.assign(size, 0);
    if (!symmetric_) {
      forward_.resize(size);
      backward_.resize(size);
    }
  }

  Tour<Cost> run() {
    nearest_neighbour_tour(0);
    for (int p = 0; p < n_; ++p) push(tour_[static_cast<std::size_t>(p)]);
    record_best();
    Tour<Cost> result;
    result.stop = StopReason::kIterationLimit;
    const bool descended = descend();
    assert(cost_matches_tour());
    if (!descended) {
      result.stop = StopReason::kTimeBudget;
    } else {
      record_best();
      result.stop = iterate(result.iterations);
    }
    record_best();
    result.order = best_;
    const auto zero = std::find(result.order.begin(), result.order.end(), Node{0});
    std::rotate(result.order.begin(), zero, result.order.end());
    result.elapsed_ns = now() - start_ns_;
    result.best_found_ns = best_found_ns_;
    return result;
  }

 private:
  // ---- costs ------------------------------------------------------------------------------------
  [[nodiscard]] Cost c(Node from, Node to) const {
    return m_[static_cast<std::size_t>(from) * static_cast<std::size_t>(n_) + static_cast<std::size_t>(to)];
  }

  // Integer costs compare exactly; real costs need a floor below which a "gain" is rounding noise, or
  // the search could cycle on moves that trade 1e-16 back and forth.
  [[nodiscard]] Cost tolerance() const {
    if constexpr (std::is_integral_v<Cost>) {
      return Cost{0};
    } else {
      Cost largest{0};
      for (Node i = 0; i < n_; ++i) {
        for (Node j = 0; j < n_; ++j) {
          if (i != j) largest = std::max(largest, static_cast<Cost>(std::abs(c(i, j))));
        }
      }
      return static_cast<Cost>(1e-9) * std::max(largest, Cost{1});
    }
  }

  [[nodiscard]] TimeNs now() const {
    if (options_.now_ns) return options_.now_ns();
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  [[nodiscard]] bool out_of_time() const { return now() - start_ns_ >= budget_.time_ns; }

  // ---- tour representation ----------------------------------------------------------------------
  [[nodiscard]] Node at(int p) const { return tour_[static_cast<std::size_t>(p)]; }
  [[nodiscard]] int pos(Node v) const { return pos_[static_cast<std::size_t>(v)]; }
  [[nodiscard]] int next_pos(int p) const { return p + 1 == n_ ? 0 : p + 1; }
  [[nodiscard]] int prev_pos(int p) const { return p == 0 ? n_ - 1 : p - 1; }
  [[nodiscard]] int wrap(int p) const { return p >= n_ ? p - n_ : (p < 0 ? p + n_ : p); }
  [[nodiscard]] Node succ(Node v) const { return at(next_pos(pos(v))); }
  [[nodiscard]] Node pred(Node v) const { return at(prev_pos(pos(v))); }
  /// Positions from p forward to q, inclusive.
  [[nodiscard]] int span(int p, int q) const { return wrap(q - p) + 1; }
  /// Steps from node `from` forward to node `v`.
  [[nodiscard]] int steps(Node from, Node v) const { return wrap(pos(v) - pos(from)); }

  void place(int p, Node v) {
    tour_[static_cast<std::size_t>(p)] = v;
    pos_[static_cast<std::size_t>(v)] = p;
  }

  void refresh_prefix_sums() {
    if (symmetric_) return;
    Cost f{0};
    Cost b{0};
    forward_[0] = Cost{0};
    backward_[0] = Cost{0};
    for (int p = 1; p < n_; ++p) {
      f += c(at(p - 1), at(p));
      b += c(at(p), at(p - 1));
      forward_[static_cast<std::size_t>(p)] = f;
      backward_[static_cast<std::size_t>(p)] = b;
    }
    forward_close_ = c(at(n_ - 1), at(0));
    backward_close_ = c(at(0), at(n_ - 1));
  }

  /// Extra cost of walking positions p..q (forward, inclusive) backwards instead: 0 when symmetric.
  [[nodiscard]] Cost reversal_penalty(int p, int q) const {
    if (symmetric_) return Cost{0};
    const auto pi = static_cast<std::size_t>(p);
    const auto qi = static_cast<std::size_t>(q);
    const auto last = static_cast<std::size_t>(n_ - 1);
    if (p <= q) return (backward_[qi] - backward_[pi]) - (forward_[qi] - forward_[pi]);
    const Cost fwd = forward_[last] - forward_[pi] + forward_close_ + forward_[qi];
    const Cost bwd = backward_[last] - backward_[pi] + backward_close_ + backward_[qi];
    return bwd - fwd;
  }

  void set_tour_from_order() {
    for (int p = 0; p < n_; ++p) pos_[static_cast<std::size_t>(at(p))] = p;
    refresh_prefix_sums();
    cost_ = closed_cost(tour_);
  }

  [[nodiscard]] Cost closed_cost(const std::vector<Node>& order) const {
    Cost total{0};
    for (int p = 0; p + 1 < n_; ++p)
      total += c(order[static_cast<std::size_t>(p)], order[static_cast<std::size_t>(p + 1)]);
    return total + c(order.back(), order.front());
  }

  /// Reverses positions p..q (forward, inclusive). A symmetric tour may reverse the complement
  /// instead — the same cycle — so the work is at most n/2 swaps.
  void reverse(int p, int q) {
    int length = span(p, q);
    if (symmetric_ && 2 * length > n_) {
      const int np = next_pos(q);
      q = prev_pos(p);
      p = np;
      length = n_ - length;
    }
    for (int k = 0; k < length / 2; ++k) {
      const Node vp = at(p);
      place(p, at(q));
      place(q, vp);
      p = next_pos(p);
      q = prev_pos(q);
    }
    refresh_prefix_sums();
  }

  /// Exchanges the adjacent blocks X = [start, start+lx) and Y = [start+lx, start+lx+ly): X Y T
  /// becomes Y X T. Y X T, X T Y and T Y X are the same cycle, so the two shortest adjacent blocks
  /// are swapped. Every block keeps its direction, so this is valid for asymmetric costs.
  void exchange(int start, int lx, int ly) {
    const int lt = n_ - lx - ly;
    assert(lx > 0 && ly > 0 && lt > 0);
    if (ly + lt < lx + ly && ly + lt <= lt + lx) {
      start = wrap(start + lx);  // swap Y and T
      lx = ly;
      ly = lt;
    } else if (lt + lx < lx + ly) {
      const int t_start = wrap(start + lx + ly);  // swap T and X (adjacent across the wrap)
      ly = lx;
      lx = lt;
      start = t_start;
    }
    std::size_t k = 0;
    for (int i = 0; i < ly; ++i) buffer_[k++] = at(wrap(start + lx + i));
    for (int i = 0; i < lx; ++i) buffer_[k++] = at(wrap(start + i));
    for (int i = 0; i < lx + ly; ++i) place(wrap(start + i), buffer_[static_cast<std::size_t>(i)]);
    refresh_prefix_sums();
  }

  // ---- don't-look queue ---------------------------------------------------------------------------
  void push(Node v) {
    auto& flag = queued_[static_cast<std::size_t>(v)];
    if (flag != 0) return;
    flag = 1;
    queue_[static_cast<std::size_t>(wrap(queue_head_ + queue_count_))] = v;
    ++queue_count_;
  }
  Node pop() {
    const Node v = queue_[static_cast<std::size_t>(queue_head_)];
    queue_head_ = next_pos(queue_head_);
    --queue_count_;
    queued_[static_cast<std::size_t>(v)] = 0;
    return v;
  }
  void clear_queue() {
    while (queue_count_ > 0) pop();
  }

  // ---- construction -------------------------------------------------------------------------------
  void build_neighbours() {
    const auto k = static_cast<std::size_t>(k_);
    out_.resize(static_cast<std::size_t>(n_) * k);
    if (!symmetric_) in_.resize(static_cast<std::size_t>(n_) * k);
    std::vector<std::pair<Cost, Node>> candidates;
    candidates.reserve(static_cast<std::size_t>(n_));
    const auto fill = [&](Node i, bool outgoing, std::vector<Node>& into) {
      candidates.clear();
      for (Node j = 0; j < n_; ++j) {
        if (j != i) candidates.emplace_back(outgoing ? c(i, j) : c(j, i), j);
      }
      // (cost, node) is a total order, so the lists do not depend on the sort algorithm.
      const auto middle = candidates.begin() + static_cast<std::ptrdiff_t>(k);
      std::partial_sort(candidates.begin(), middle, candidates.end());
      for (std::size_t r = 0; r < k; ++r) into[static_cast<std::size_t>(i) * k + r] = candidates[r].second;
    };
    for (Node i = 0; i < n_; ++i) {
      fill(i, true, out_);
      if (!symmetric_) fill(i, false, in_);
    }
  }
  /// Candidates j with a cheap edge i → j, cheapest first.
  [[nodiscard]] const Node* out_of(Node i) const {
    return out_.data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(k_);
  }
  /// Candidates j with a cheap edge j → i, cheapest first.
  [[nodiscard]] const Node* in_of(Node i) const {
    return (symmetric_ ? out_ : in_).data() + static_cast<std::size_t>(i) * static_cast<std::size_t>(k_);
  }

  void nearest_neighbour_tour(Node first) {
    // The don't-look flags are all clear here; borrow them as "already visited" marks.
    std::vector<std::uint8_t>& used = queued_;
    clear_queue();
    Node current = first;
    used[static_cast<std::size_t>(current)] = 1;
    place(0, current);
    for (int p = 1; p < n_; ++p) {
      Node chosen = -1;
      // The candidate list usually has a free node; otherwise scan the row.
      for (int r = 0; r < k_ && chosen < 0; ++r) {
        const Node j = out_of(current)[r];
        if (used[static_cast<std::size_t>(j)] == 0) chosen = j;
      }
      if (chosen < 0) {
        for (Node j = 0; j < n_; ++j) {
          if (used[static_cast<std::size_t>(j)] == 0 && (chosen < 0 || c(current, j) < c(current, chosen))) chosen = j;
        }
      }
      used[static_cast<std::size_t>(chosen)] = 1;
      place(p, chosen);
      current = chosen;
    }
    std::fill(used.begin(), used.end(), std::uint8_t{0});
    set_tour_from_order();
  }

  // ---- local search -------------------------------------------------------------------------------
  /// Improves until no queued node has an improving move. Returns false if the time ran out first
  /// (the tour is then still a valid tour and cost_ its cost).
  bool descend() {
    std::uint32_t polls = 0;
    while (queue_count_ > 0) {
      if ((++polls & 63U) == 0 && out_of_time()) {
        clear_queue();
        return false;
      }
      const Node a = pop();
      if (two_opt(a) || or_opt(a) || or3opt(a)) push(a);
    }
    return true;
  }

  void apply_gain(Cost gain, std::initializer_list<Node> touched) {
    cost_ -= gain;
    for (const Node v : touched) push(v);
  }

  /// 2-opt: drop a → succ(a) and x → succ(x), add a → x and succ(a) → succ(x), reversing succ(a)..x;
  /// and the mirror image on a's incoming edge.
  bool two_opt(Node a) {
    const Node s = succ(a);
    const Cost as = c(a, s);
    for (int r = 0; r < k_; ++r) {
      const Node x = out_of(a)[r];
      const Cost g1 = as - c(a, x);
      if (g1 <= eps_) break;
      if (x == s) continue;
      const Node d = succ(x);
      const Cost gain = g1 + c(x, d) - c(s, d) - reversal_penalty(pos(s), pos(x));
      if (gain > eps_) {
        reverse(pos(s), pos(x));
        apply_gain(gain, {a, s, x, d});
        return true;
      }
    }
    const Node p = pred(a);
    const Cost pa = c(p, a);
    for (int r = 0; r < k_; ++r) {
      const Node x = in_of(a)[r];
      const Cost g1 = pa - c(x, a);
      if (g1 <= eps_) break;
      if (x == p) continue;
      const Node e = pred(x);  // e x … p a  →  e p … x a
      const Cost gain = g1 + c(e, x) - c(e, p) - reversal_penalty(pos(x), pos(p));
      if (gain > eps_) {
        reverse(pos(x), pos(p));
        apply_gain(gain, {a, p, x, e});
        return true;
      }
    }
    return false;
  }

  /// Or-opt: move a segment of 1–3 nodes that starts or ends at a to between two other adjacent
  /// nodes c → d, in its own direction or reversed.
  bool or_opt(Node a) {
    for (int length = 1; length <= 3 && length <= n_ - 2; ++length) {
      for (int end = 0; end < (length == 1 ? 1 : 2); ++end) {
        const int i = end == 0 ? pos(a) : wrap(pos(a) - length + 1);
        const int j = wrap(i + length - 1);
        if (move_segment(i, j, length)) return true;
      }
    }
    return false;
  }

  bool move_segment(int i, int j, int length) {
    const Node first = at(i);
    const Node last = at(j);
    const Node p = at(prev_pos(i));
    const Node f = at(next_pos(j));
    const Cost removal = c(p, first) + c(last, f) - c(p, f);
    if (removal <= eps_) return false;
    const Cost flip = reversal_penalty(i, j);
    const auto in_segment = [&](Node v) { return wrap(pos(v) - i) < length; };
    const auto valid = [&](Node cn, Node dn) { return cn != p && !in_segment(cn) && !in_segment(dn); };
    // Four candidate sources: the new edge into the segment's head, out of its tail, or the same for
    // the reversed segment.
    for (int r = 0; r < k_; ++r) {  // forward, c → first cheap
      const Node cn = in_of(first)[r];
      const Cost g = removal - c(cn, first);
      if (g <= eps_) break;
      if (in_segment(cn) || cn == p) continue;
      const Node dn = succ(cn);
      if (try_insert(g + c(cn, dn) - c(last, dn), i, length, cn, false, {p, f, first, last, cn, dn})) return true;
    }
    for (int r = 0; r < k_; ++r) {  // forward, last → d cheap
      const Node dn = out_of(last)[r];
      const Cost g = removal - c(last, dn);
      if (g <= eps_) break;
      const Node cn = pred(dn);
      if (!valid(cn, dn)) continue;
      if (try_insert(g + c(cn, dn) - c(cn, first), i, length, cn, false, {p, f, first, last, cn, dn})) return true;
    }
    for (int r = 0; r < k_; ++r) {  // reversed, c → last cheap
      const Node cn = in_of(last)[r];
      const Cost g = removal - flip - c(cn, last);
      if (g <= eps_) break;
      if (in_segment(cn) || cn == p) continue;
      const Node dn = succ(cn);
      if (try_insert(g + c(cn, dn) - c(first, dn), i, length, cn, true, {p, f, first, last, cn, dn})) return true;
    }
    for (int r = 0; r < k_; ++r) {  // reversed, first → d cheap
      const Node dn = out_of(first)[r];
      const Cost g = removal - flip - c(first, dn);
      if (g <= eps_) break;
      const Node cn = pred(dn);
      if (!valid(cn, dn)) continue;
      if (try_insert(g + c(cn, dn) - c(cn, last), i, length, cn, true, {p, f, first, last, cn, dn})) return true;
    }
    return false;
  }

  /// Applies "segment at positions i.. (length nodes) goes between cn and succ(cn)" if gain > 0.
  bool try_insert(Cost gain, int i, int length, Node cn, bool reversed, std::initializer_list<Node> touched) {
    if (gain <= eps_) return false;
    const Node first = at(i);
    const Node last = at(wrap(i + length - 1));
    // Everything outside the segment lies on the path f … p, so cn is after the segment.
    exchange(i, length, span(wrap(i + length), pos(cn)));
    if (reversed && length > 1) reverse(pos(first), pos(last));
    apply_gain(gain, touched);
    return true;
  }

  /// Or-3opt, the reversal-free segment exchange: a s…b x…y z becomes a x…y s…b z (drop a→s, b→x,
  /// y→z; add a→x, y→s, b→z). Every edge keeps its direction.
  bool or3opt(Node a) {
    const Node s = succ(a);
    const Cost as = c(a, s);
    for (int r = 0; r < k_; ++r) {
      const Node x = out_of(a)[r];
      const Cost g1 = as - c(a, x);
      if (g1 <= eps_) break;
      if (x == s) continue;
      const Node b = pred(x);
      const Cost g2 = g1 + c(b, x);
      const int x_to_a = steps(x, a);
      for (int t = 0; t < k_; ++t) {
        const Node y = in_of(s)[t];
        const Cost g3 = g2 - c(y, s);
        if (g3 <= eps_) break;
        if (steps(x, y) >= x_to_a) continue;  // y must lie on x … pred(a)
        const Node z = succ(y);
        const Cost gain = g3 + c(y, z) - c(b, z);
        if (gain > eps_) {
          exchange(pos(s), span(pos(s), pos(b)), span(pos(x), pos(y)));
          apply_gain(gain, {a, s, b, x, y, z});
          return true;
        }
      }
    }
    return false;
  }

  // ---- iterated local search ----------------------------------------------------------------------
  /// Local double bridge: exchange two short adjacent segments at a random place.
  void perturb() {
    const int longest = std::max(1, std::min(options_.perturbation_segment_max, (n_ - 1) / 2));
    const int p0 = rng_.below(n_);
    const int lx = 1 + rng_.below(longest);
    const int ly = 1 + rng_.below(longest);
    const int start = next_pos(p0);
    const Node a = at(p0);
    const Node s = at(start);
    const Node b = at(wrap(start + lx - 1));
    const Node x = at(wrap(start + lx));
    const Node y = at(wrap(start + lx + ly - 1));
    const Node z = at(wrap(start + lx + ly));
    const Cost delta = c(a, x) + c(y, s) + c(b, z) - c(a, s) - c(b, x) - c(y, z);
    exchange(start, lx, ly);
    cost_ += delta;
    for (const Node v : {a, s, b, x, y, z}) push(v);
  }

  /// The iterated search. The incumbent (the tour perturbed next) is replaced by a repaired tour that is
  /// no worse; after `restart_after` rounds without a strict improvement of the incumbent it restarts
  /// from a nearest-neighbour tour at a random node, because a deep local optimum can hold a
  /// no-worse acceptance for good (kro124p: 150k rounds stuck at +1.9 % before restarts were added).
  /// The best tour ever seen is kept apart, so the answer only ever improves.
  StopReason iterate(std::int64_t& iterations) {
    incumbent_ = tour_;
    Cost incumbent_cost = cost_;
    std::int64_t stale = 0;
    const std::int64_t restart_after =
        options_.restart_after > 0 ? options_.restart_after : std::max<std::int64_t>(1000, 20 * std::int64_t{n_});
    for (;;) {
      if (as_double(best_cost_) <= budget_.stop_at_cost) return StopReason::kReachedTarget;
      if (budget_.max_iterations >= 0 && iterations >= budget_.max_iterations) return StopReason::kIterationLimit;
      if (out_of_time()) return StopReason::kTimeBudget;
      bool finished = true;
      if (stale >= restart_after) {
        nearest_neighbour_tour(static_cast<Node>(rng_.below(n_)));
        for (int p = 0; p < n_; ++p) push(at(p));
        finished = descend();
        incumbent_ = tour_;
        incumbent_cost = cost_;
        stale = 0;
      } else {
        perturb();
        finished = descend();
        if (cost_ <= incumbent_cost) {
          stale = cost_ < incumbent_cost ? 0 : stale + 1;
          incumbent_ = tour_;
          incumbent_cost = cost_;
        } else {
          ++stale;
          tour_ = incumbent_;
          set_tour_from_order();
        }
      }
      ++iterations;
      assert(cost_matches_tour());
      record_best();
      if (!finished) return StopReason::kTimeBudget;
    }
  }

  /// Debug check that the incrementally tracked cost is the tour's cost (every move's gain is right).
  [[nodiscard]] bool cost_matches_tour() const {
    const double exact = as_double(closed_cost(tour_));
    return std::abs(as_double(cost_) - exact) <= 1e-9 * std::max(1.0, std::abs(exact));
  }

  /// Keeps the current tour if it is the best seen (strictly better, or the first).
  void record_best() {
    if (have_best_ && !(cost_ < best_cost_)) return;
    best_ = tour_;
    best_cost_ = cost_;
    have_best_ = true;
    best_found_ns_ = now() - start_ns_;
    if (options_.on_improvement) options_.on_improvement(as_double(best_cost_), best_found_ns_);
  }

  int n_;
  const Cost* m_;
  bool symmetric_;
  const SolverOptions& options_;
  const Budget& budget_;
  Rng rng_;
  TimeNs start_ns_ = 0;
  TimeNs best_found_ns_ = 0;
  int k_ = 1;
  Cost eps_{};
  std::vector<Node> out_, in_;
  std::vector<Node> tour_, pos_, best_, incumbent_, buffer_;
  std::vector<Cost> forward_, backward_;
  Cost forward_close_{}, backward_close_{};
  std::vector<Node> queue_;
  std::vector<std::uint8_t> queued_;
  int queue_head_ = 0;
  int queue_count_ = 0;
  Cost cost_{};
  Cost best_cost_{};
  bool have_best_ = false;
};

template <class Cost>
Tour<Cost> solve_small(const CostMatrix<Cost>& costs) {
  Tour<Cost> result;
  const auto n = static_cast<Node>(costs.size());
  for (Node v = 0; v < n; ++v) result.order.push_back(v);
  if (n == 3) {
    const std::vector<Node> other{0, 2, 1};
    if (closed_tour_cost(costs, other) < closed_tour_cost(costs, result.order)) result.order = other;
  }
  result.stop = StopReason::kCompleted;
  return result;
}

}  // namespace

template <class Cost>
Tour<Cost> solve(const CostMatrix<Cost>& costs, const Budget& budget, const SolverOptions& options) {
  Tour<Cost> result;
  if (costs.size() <= 3) {
    result = solve_small(costs);
  } else {
    Search<Cost> search(costs, options, budget);
    result = search.run();
  }
  result.cost = closed_tour_cost(costs, result.order);
  return result;
}

template <class Cost>
Tour<Cost> solve_open_path(const CostMatrix<Cost>& costs, Node start, const Budget& budget,
                           const SolverOptions& options) {
  assert(start >= 0 && static_cast<std::size_t>(start) < costs.size());
  // Entering the start is free, so the closed tour's last edge costs nothing and the tour, read from
  // the start, is an open path ending anywhere (DESIGN §1, GVI step 6).
  CostMatrix<Cost> open = costs;
  for (std::size_t i = 0; i < costs.size(); ++i) open(i, static_cast<std::size_t>(start)) = Cost{0};
  Tour<Cost> result = solve(open, budget, options);
  const auto at_start = std::find(result.order.begin(), result.order.end(), start);
  std::rotate(result.order.begin(), at_start, result.order.end());
  result.cost = open_path_cost(costs, result.order);
  return result;
}

template Tour<std::int64_t> solve(const CostMatrix<std::int64_t>&, const Budget&, const SolverOptions&);
template Tour<double> solve(const CostMatrix<double>&, const Budget&, const SolverOptions&);
template Tour<std::int64_t> solve_open_path(const CostMatrix<std::int64_t>&, Node, const Budget&, const SolverOptions&);
template Tour<double> solve_open_path(const CostMatrix<double>&, Node, const Budget&, const SolverOptions&);

}  // namespace ballast::mission::tsp
