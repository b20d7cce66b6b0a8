#pragma once
// The planners' random numbers: SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number
// generators", OOPSLA 2014), seeded from (seed, stream) so that each planning iteration draws its own
// reproducible sequence whatever happened before. Written out rather than std::uniform_real_distribution, whose
// output is implementation-defined: the same seed gives the same samples with every standard library.
#include <cstdint>

namespace ballast::mission {

class SampleStream {
 public:
  SampleStream(std::uint64_t seed, std::uint64_t stream) : state_(mix(seed ^ mix(stream + 0x9E3779B97F4A7C15ULL))) {}

  std::uint64_t next() {
    state_ += 0x9E3779B97F4A7C15ULL;
    return mix(state_);
  }
  /// Uniform in [0, 1) with 53 random bits.
  double uniform01() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

 private:
  static std::uint64_t mix(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  std::uint64_t state_;
};

}  // namespace ballast::mission
