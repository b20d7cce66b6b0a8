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

}  // namespace ballast::mission
