#pragma once
// Random tank layouts of our own (issue 8: "any valid scenario file with a different layout — other grid sizes,
// other compartment and manhole sizes and positions, priors off by up to 0.3 m / 10 % — must work as well"), as
// scenario YAML (docs/scenarios.md "Random layouts"). `ballast-sim random --seed N` writes one; flying a few dozen
// with ballast-mission is how the session-17 sweep found a manhole exit point inside a web frame's ring.
//
// Same seed → the same text on every platform (sim::Rng, our own transforms; numbers printed with fixed
// precision). Every layout validates (tests/unit/sim/random_layout_test.cpp checks a few hundred seeds).
#include <cstdint>
#include <string>

namespace ballast::sim {

/// The ranges a random layout is drawn from (docs/scenarios.md lists them).
struct RandomLayoutRanges {
  double length_min_m = 3.0, length_max_m = 5.5;  ///< each column's x extent
  double width_min_m = 2.4, width_max_m = 4.5;    ///< each row's y extent
  double height_min_m = 2.4, height_max_m = 4.0;  ///< the tank's interior height
  double extra_opening_probability = 0.4;         ///< a neighbour pair beyond the spanning tree gets an opening
  double large_opening_probability = 0.25;        ///< an opening is large (else a manhole)
  double cap_min_height_m = 3.4;                  ///< a tank taller than this ...
  double cap_probability = 0.7;                   ///< ... is flown under a 3 m height cap this often
  double prior_error_probability = 0.5;           ///< a compartment's prior is off (≤ 0.3 m, ≤ 10 %)
};

/// A random layout's scenario YAML: a 1–2 × 1–3 grid (2–6 compartments) of unequal columns and rows, openings
/// joining every compartment (a random spanning tree of neighbour pairs, plus extra pairs), manholes of 0.5–0.7 ×
/// 0.7–1.3 m off their walls' centres and large openings, L or bulb longitudinals, web frames, brackets,
/// stiffeners and anodes of random spacing and depth, δ_max 1.25 or 1.5 m, 0.85 or 1.0 m/s, and priors off by up
/// to 0.3 m and 10 %. The start is in K1, 0.9 m or more from its walls, 1 m up.
/// `seed` ≤ kMaxRandomLayoutSeed: it is also the scenario's seed, which the scenario file holds as a number.
std::string random_layout_yaml(std::uint64_t seed, const RandomLayoutRanges& ranges = {});

/// The largest seed a scenario file takes (docs/scenarios.md, `seed`).
inline constexpr std::uint64_t kMaxRandomLayoutSeed = 9'000'000'000'000'000ULL;

}  // namespace ballast::sim
