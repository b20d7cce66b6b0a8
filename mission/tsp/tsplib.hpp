#pragma once
// TSPLIB text format (Reinelt, "TSPLIB 95", Universität Heidelberg, 1995), the subset the shared
// benchmark set uses:
//   * TYPE: TSP  with EDGE_WEIGHT_TYPE: EUC_2D and a NODE_COORD_SECTION of "id x y" lines;
//     the cost of i–j is nint(sqrt(dx² + dy²)) (TSPLIB 95 §2.1, nint = round half up);
//   * TYPE: ATSP with EDGE_WEIGHT_TYPE: EXPLICIT, EDGE_WEIGHT_FORMAT: FULL_MATRIX and an
//     EDGE_WEIGHT_SECTION of DIMENSION² integers in any line layout, row = from, column = to; the
//     diagonal (a large sentinel in the files) is kept as written and never used by the solver.
// Anything else is refused, never guessed: an unknown or repeated keyword, an unsupported TYPE /
// EDGE_WEIGHT_TYPE / EDGE_WEIGHT_FORMAT, a data section before the keywords it depends on, a node id
// out of range or repeated, a missing or extra field or weight, a malformed or out-of-range number, a
// missing section. The error names the 1-based line and the reason: "line 12: NODE_COORD_SECTION: …".
// Pure function of the text: no file access (the caller reads the file).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/result.hpp"
#include "mission/tsp/cost_matrix.hpp"

namespace ballast::mission::tsp {

enum class ProblemType : std::uint8_t { kSymmetric, kAsymmetric };  ///< TYPE: TSP / TYPE: ATSP

struct TsplibInstance {
  std::string name;     ///< NAME (may be empty)
  std::string comment;  ///< COMMENT lines, joined with "; "
  ProblemType type = ProblemType::kSymmetric;
  IntCostMatrix costs;  ///< DIMENSION × DIMENSION, TSPLIB integer convention
};

/// Largest DIMENSION accepted: the solver keeps a dense matrix (8 n² bytes, 200 MB at 5000).
inline constexpr std::size_t kMaxTsplibDimension = 5000;
/// Largest coordinate magnitude accepted for EUC_2D, so every distance and tour sum fits in int64.
inline constexpr double kMaxTsplibCoordinate = 1e9;
/// Largest explicit weight magnitude accepted, so every tour sum fits in int64.
inline constexpr std::int64_t kMaxTsplibWeight = 1'000'000'000'000;

/// Parses a TSPLIB file's text. Errors read "line N: reason".
Result<TsplibInstance> parse_tsplib(std::string_view text);

/// TSPLIB EUC_2D distance: nint(sqrt(dx² + dy²)), nint(v) = (int)(v + 0.5).
std::int64_t euc_2d_distance(double x1, double y1, double x2, double y2);

}  // namespace ballast::mission::tsp
