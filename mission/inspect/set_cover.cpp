#include "mission/inspect/set_cover.hpp"

#include <algorithm>
#include <queue>

namespace ballast::mission {
namespace {

std::uint32_t coverable_count(const CoverSets& sets, std::vector<std::uint8_t>& scratch) {
  scratch.assign(sets.element_count, 0);
  std::uint32_t n = 0;
  for (const std::uint32_t e : sets.elements) {
    if (scratch[e] == 0) {
      scratch[e] = 1;
      ++n;
    }
  }
  return n;
}

std::uint32_t marginal_gain(const CoverSets& sets, std::size_t s, const std::vector<std::uint8_t>& covered) {
  std::uint32_t g = 0;
  for (const std::uint32_t e : sets.set(s)) g += covered[e] == 0 ? 1U : 0U;
  return g;
}

void take(const CoverSets& sets, std::size_t s, std::uint32_t gain, std::vector<std::uint8_t>& covered,
          CoverResult& out) {
  for (const std::uint32_t e : sets.set(s)) covered[e] = 1;
  out.selected.push_back(static_cast<std::int32_t>(s));
  out.gains.push_back(gain);
  out.covered += gain;
}

}  // namespace

CoverResult greedy_cover(const CoverSets& sets, std::uint32_t min_gain) {
  CoverResult out;
  std::vector<std::uint8_t> covered;
  out.coverable = coverable_count(sets, covered);
  covered.assign(sets.element_count, 0);
  min_gain = std::max<std::uint32_t>(min_gain, 1);

  struct Entry {
    std::uint32_t bound;
    std::int32_t set;
  };
  // Max-heap on the bound; equal bounds: the lower set index first (plain greedy's tie rule).
  const auto lower_priority = [](const Entry& a, const Entry& b) {
    return a.bound < b.bound || (a.bound == b.bound && a.set > b.set);
  };
  std::vector<Entry> storage;
  storage.reserve(sets.set_count());
  for (std::size_t s = 0; s < sets.set_count(); ++s) {
    const auto size = static_cast<std::uint32_t>(sets.set(s).size());
    if (size >= min_gain) storage.push_back({size, static_cast<std::int32_t>(s)});
  }
  std::priority_queue<Entry, std::vector<Entry>, decltype(lower_priority)> heap(lower_priority, std::move(storage));
  while (!heap.empty()) {
    const Entry top = heap.top();
    heap.pop();
    const std::uint32_t gain = marginal_gain(sets, static_cast<std::size_t>(top.set), covered);
    ++out.evaluations;
    if (gain < min_gain) continue;  // bounds only shrink: it can never qualify again
    // Every other entry's true gain ≤ its bound ≤ top.bound; when the re-priced gain still equals the
    // bound, no other set beats it, and a tie with a bound equal to it has a larger index.
    if (gain == top.bound) {
      take(sets, static_cast<std::size_t>(top.set), gain, covered, out);
    } else {
      heap.push({gain, top.set});
    }
  }
  return out;
}

CoverResult greedy_cover_plain(const CoverSets& sets, std::uint32_t min_gain) {
  CoverResult out;
  std::vector<std::uint8_t> covered;
  out.coverable = coverable_count(sets, covered);
  covered.assign(sets.element_count, 0);
  min_gain = std::max<std::uint32_t>(min_gain, 1);
  std::vector<std::uint8_t> taken(sets.set_count(), 0);
  for (;;) {
    std::uint32_t best_gain = 0;
    std::size_t best = sets.set_count();
    for (std::size_t s = 0; s < sets.set_count(); ++s) {
      if (taken[s] != 0) continue;
      const std::uint32_t g = marginal_gain(sets, s, covered);
      ++out.evaluations;
      if (g > best_gain) {
        best_gain = g;
        best = s;
      }
    }
    if (best == sets.set_count() || best_gain < min_gain) break;
    taken[best] = 1;
    take(sets, best, best_gain, covered, out);
  }
  return out;
}

CoverImproveStats improve_cover(const CoverSets& sets, std::uint32_t max_loss, std::int32_t max_passes,
                                CoverResult& cover) {
  CoverImproveStats stats;
  const std::size_t n_sets = sets.set_count();
  const std::uint32_t n_elements = sets.element_count;
  // Which sets hold each element (compressed rows, sets in increasing index).
  std::vector<std::uint32_t> holders_offset(static_cast<std::size_t>(n_elements) + 1, 0);
  for (const std::uint32_t e : sets.elements) ++holders_offset[e + 1];
  for (std::size_t e = 0; e < n_elements; ++e) holders_offset[e + 1] += holders_offset[e];
  std::vector<std::uint32_t> holders(sets.elements.size());
  {
    std::vector<std::uint32_t> fill(holders_offset.begin(), holders_offset.end() - 1);
    for (std::size_t s = 0; s < n_sets; ++s) {
      for (const std::uint32_t e : sets.set(s)) holders[fill[e]++] = static_cast<std::uint32_t>(s);
    }
  }
  std::size_t largest = 0;
  for (std::size_t s = 0; s < n_sets; ++s) largest = std::max(largest, sets.set(s).size());

  // How many selected sets hold each element.
  std::vector<std::uint32_t> count(n_elements, 0);
  std::vector<std::uint8_t> selected(n_sets, 0);
  std::vector<std::int32_t> sel;
  for (const std::int32_t s : cover.selected) {
    if (s < 0 || static_cast<std::size_t>(s) >= n_sets || selected[static_cast<std::size_t>(s)] != 0) continue;
    selected[static_cast<std::size_t>(s)] = 1;
    sel.push_back(s);
    for (const std::uint32_t e : sets.set(static_cast<std::size_t>(s))) ++count[e];
  }
  const auto covered_now = [&] {
    std::uint32_t n = 0;
    for (const std::uint32_t c : count) n += c > 0 ? 1U : 0U;
    return n;
  };
  stats.covered_before = covered_now();
  const auto own = [&](std::int32_t s) {
    std::uint32_t n = 0;
    for (const std::uint32_t e : sets.set(static_cast<std::size_t>(s))) n += count[e] == 1 ? 1U : 0U;
    return n;
  };
  const auto remove = [&](std::int32_t s) {
    selected[static_cast<std::size_t>(s)] = 0;
    for (const std::uint32_t e : sets.set(static_cast<std::size_t>(s))) --count[e];
  };
  const auto add = [&](std::int32_t s) {
    selected[static_cast<std::size_t>(s)] = 1;
    for (const std::uint32_t e : sets.set(static_cast<std::size_t>(s))) ++count[e];
  };

  std::vector<std::uint32_t> in_b(n_elements, 0);  // stamp: the element is in b
  std::uint32_t stamp = 0;
  std::vector<std::uint32_t> lonely;           // L: the elements only a and b cover
  std::vector<std::uint32_t> hits(n_sets, 0);  // per candidate, how many of L it holds
  std::vector<std::uint32_t> touched;
  std::vector<std::uint32_t> rarest;

  for (stats.passes = 0; stats.passes < max_passes;) {
    ++stats.passes;
    bool changed = false;
    for (std::size_t i = 0; i < sel.size();) {  // drops
      if (own(sel[i]) == 0) {
        remove(sel[i]);
        sel.erase(sel.begin() + static_cast<std::ptrdiff_t>(i));
        ++stats.dropped;
        changed = true;
      } else {
        ++i;
      }
    }
    std::vector<std::uint32_t> owns(sel.size());
    for (std::size_t i = 0; i < sel.size(); ++i) owns[i] = own(sel[i]);
    for (std::size_t i = 0; i < sel.size(); ++i) {
      for (std::size_t j = i + 1; j < sel.size(); ++j) {
        if (owns[i] + owns[j] > largest + max_loss) continue;
        const std::int32_t a = sel[i];
        const std::int32_t b = sel[j];
        if (++stamp == 0) {
          std::fill(in_b.begin(), in_b.end(), 0U);
          stamp = 1;
        }
        for (const std::uint32_t e : sets.set(static_cast<std::size_t>(b))) in_b[e] = stamp;
        lonely.clear();
        for (const std::uint32_t e : sets.set(static_cast<std::size_t>(a))) {
          if (count[e] == (in_b[e] == stamp ? 2U : 1U)) lonely.push_back(e);
        }
        for (const std::uint32_t e : sets.set(static_cast<std::size_t>(b))) {
          if (count[e] == 1) lonely.push_back(e);  // held by b alone (not a: a's count would be 2)
        }
        const auto need = static_cast<std::uint32_t>(lonely.size());
        if (need > largest + max_loss) continue;
        // A set that misses more than max_loss of L misses one of its max_loss + 1 rarest elements: the
        // candidates are their holders.
        rarest.assign(lonely.begin(), lonely.end());
        const std::size_t keep = std::min<std::size_t>(rarest.size(), max_loss + 1U);
        std::partial_sort(rarest.begin(), rarest.begin() + static_cast<std::ptrdiff_t>(keep), rarest.end(),
                          [&](std::uint32_t x, std::uint32_t y) {
                            const std::uint32_t hx = holders_offset[x + 1] - holders_offset[x];
                            const std::uint32_t hy = holders_offset[y + 1] - holders_offset[y];
                            return hx < hy || (hx == hy && x < y);
                          });
        constexpr std::uint32_t kCandidate = 1U << 31U;  // hits[c]: flag, and L's elements c holds below it
        touched.clear();
        for (std::size_t r = 0; r < keep; ++r) {
          const std::uint32_t e = rarest[r];
          for (std::uint32_t h = holders_offset[e]; h < holders_offset[e + 1]; ++h) {
            const std::uint32_t c = holders[h];
            if (hits[c] == 0) {
              touched.push_back(c);
              hits[c] = kCandidate;
            }
          }
        }
        for (const std::uint32_t e : lonely) {
          for (std::uint32_t h = holders_offset[e]; h < holders_offset[e + 1]; ++h) {
            std::uint32_t& v = hits[holders[h]];
            if ((v & kCandidate) != 0) ++v;
          }
        }
        std::int32_t best = -1;
        std::uint32_t best_lost = max_loss + 1;
        std::uint32_t best_new = 0;
        for (const std::uint32_t c : touched) {
          const std::uint32_t held = hits[c] & ~kCandidate;
          hits[c] = 0;
          if (static_cast<std::int32_t>(c) == a || static_cast<std::int32_t>(c) == b) continue;
          const std::uint32_t lost = need - held;
          if (lost > max_loss) continue;
          std::uint32_t added = 0;
          if (selected[c] == 0) {
            for (const std::uint32_t e : sets.set(c)) added += count[e] == 0 ? 1U : 0U;
          }
          if (lost < best_lost ||
              (lost == best_lost && (added > best_new || (added == best_new && static_cast<std::int32_t>(c) < best)))) {
            best = static_cast<std::int32_t>(c);
            best_lost = lost;
            best_new = added;
          }
        }
        if (best < 0) continue;
        remove(a);
        remove(b);
        if (selected[static_cast<std::size_t>(best)] == 0) {
          add(best);
          sel[i] = best;
        } else {
          sel.erase(sel.begin() + static_cast<std::ptrdiff_t>(i));  // c is selected already: a and b go
          --j;                                                      // sel[j] moved down one with the erase
        }
        sel.erase(sel.begin() + static_cast<std::ptrdiff_t>(j));
        ++stats.merged;
        stats.lost += best_lost;
        changed = true;
        owns.assign(sel.size(), 0);
        for (std::size_t k = 0; k < sel.size(); ++k) owns[k] = own(sel[k]);
        j = i;  // sel[i] is new: its pairs again
        if (i >= sel.size()) break;
      }
    }
    if (!changed) break;
  }
  cover.selected = sel;
  cover.gains.assign(sel.size(), 0);
  for (std::size_t i = 0; i < sel.size(); ++i) cover.gains[i] = own(sel[i]);
  stats.covered_after = covered_now();
  cover.covered = stats.covered_after;
  return stats;
}

}  // namespace ballast::mission
