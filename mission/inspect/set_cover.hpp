#pragma once
// Greedy set cover for GVI viewpoint selection (the paper's Algorithm 1, lines 5–10): repeatedly take the
// viewpoint that sees the most still-uncovered voxels, until every remaining gain is below Γ_v,min.
//
// Two implementations of the same selection:
//   greedy_cover        lazy greedy (Minoux, "Accelerated greedy algorithms for maximizing submodular set
//                       functions", 1978): a max-heap of gain upper bounds; a popped set is re-priced and
//                       taken only if it still beats every bound, else pushed back. Coverage gain is
//                       submodular (a set's gain only shrinks as others are taken), so stale bounds are
//                       upper bounds and the choice is exactly plain greedy's.
//   greedy_cover_plain  the textbook loop: re-count every set each round, O(rounds × Σ|set|). The reference
//                       the tests compare against.
// Ties go to the lowest set index in both, so they return the same sequence, not just the same set.
#include <cstdint>
#include <span>
#include <vector>

namespace ballast::mission {

/// Sets over the elements 0..element_count-1 in compressed rows: set s holds
/// elements[offsets[s] .. offsets[s + 1]). Elements of a set are distinct.
struct CoverSets {
  std::vector<std::uint32_t> offsets{0};
  std::vector<std::uint32_t> elements;
  std::uint32_t element_count = 0;

  [[nodiscard]] std::size_t set_count() const { return offsets.size() - 1; }
  [[nodiscard]] std::span<const std::uint32_t> set(std::size_t s) const {
    return {elements.data() + offsets[s], offsets[s + 1] - offsets[s]};
  }
  void clear() {
    offsets.assign(1, 0);
    elements.clear();
    element_count = 0;
  }
  /// Appends a set (its elements must be < element_count and distinct).
  void add_set(std::span<const std::uint32_t> members) {
    elements.insert(elements.end(), members.begin(), members.end());
    offsets.push_back(static_cast<std::uint32_t>(elements.size()));
  }
};

struct CoverResult {
  std::vector<std::int32_t> selected;  ///< set indices in the order they were taken
  std::vector<std::uint32_t> gains;    ///< each one's marginal gain when it was taken
  std::uint32_t covered = 0;           ///< elements covered by the selection
  std::uint32_t coverable = 0;         ///< elements in at least one set
  std::uint64_t evaluations = 0;       ///< set re-pricings done (the cost lazy greedy saves)
};

/// Lazy greedy: takes sets while the best marginal gain is ≥ min_gain (min_gain 0 is treated as 1: a set
/// that adds nothing is never taken).
CoverResult greedy_cover(const CoverSets& sets, std::uint32_t min_gain);
/// Plain greedy, the same selection (reference for tests).
CoverResult greedy_cover_plain(const CoverSets& sets, std::uint32_t min_gain);

}  // namespace ballast::mission
