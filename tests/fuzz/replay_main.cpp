// Smoke driver for the g++ build: replays the target's seed corpus, then `--iterations` deterministic
// mutations of it (bit flips, byte overwrites with interesting values, insertions, deletions,
// truncations, splices), with a fixed seed so every run exercises the same inputs. Files given on the
// command line are replayed too (a crash input from a libFuzzer run). `--write-corpus DIR` writes the
// seeds as files for libFuzzer.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fuzz_target.hpp"

namespace {

struct Rng {  // xorshift64*: deterministic, no library state
  std::uint64_t s;
  std::uint64_t next() {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    return s * 2685821657736338717ULL;
  }
  std::size_t below(std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(next() % n); }
};

std::vector<std::uint8_t> mutate(const std::vector<std::vector<std::uint8_t>>& corpus, Rng& rng) {
  std::vector<std::uint8_t> v = corpus[rng.below(corpus.size())];
  const std::size_t rounds = 1 + rng.below(4);
  static const std::uint8_t interesting[] = {0x00, 0x01, 0x7F, 0x80, 0xFF, 0xFA, 0xFD, 0xFE, 0x24, 0x0A, 0xC0, 0x40};
  for (std::size_t r = 0; r < rounds; ++r) {
    switch (rng.below(7)) {
      case 0:
        if (!v.empty()) v[rng.below(v.size())] ^= static_cast<std::uint8_t>(1U << rng.below(8));
        break;
      case 1:
        if (!v.empty()) v[rng.below(v.size())] = interesting[rng.below(sizeof(interesting))];
        break;
      case 2:
        v.insert(v.begin() + static_cast<long>(rng.below(v.size() + 1)), static_cast<std::uint8_t>(rng.next()));
        break;
      case 3:
        if (!v.empty()) v.erase(v.begin() + static_cast<long>(rng.below(v.size())));
        break;
      case 4:
        v.resize(rng.below(v.size() + 1));
        break;
      case 5: {
        const auto& other = corpus[rng.below(corpus.size())];
        const std::size_t from = rng.below(other.size() + 1);
        v.insert(v.begin() + static_cast<long>(rng.below(v.size() + 1)), other.begin() + static_cast<long>(from),
                 other.end());
        break;
      }
      default:
        if (v.size() >= 2) {  // overwrite a 16-bit field with a random value
          const std::size_t at = rng.below(v.size() - 1);
          v[at] = static_cast<std::uint8_t>(rng.next());
          v[at + 1] = static_cast<std::uint8_t>(rng.next());
        }
        break;
    }
  }
  return v;
}

void run(const std::vector<std::uint8_t>& input) { (void)LLVMFuzzerTestOneInput(input.data(), input.size()); }

}  // namespace

int main(int argc, char** argv) {
  long iterations = 2000;
  std::string corpus_dir;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--iterations" && i + 1 < argc) {
      iterations = std::strtol(argv[++i], nullptr, 10);
    } else if (a == "--write-corpus" && i + 1 < argc) {
      corpus_dir = argv[++i];
    } else if (a == "--help" || a == "-h") {
      std::printf("usage: %s [--iterations N] [--write-corpus DIR] [input files...]\n", argv[0]);
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "%s: unknown option '%s'\n", argv[0], a.c_str());
      return 2;
    } else {
      files.push_back(a);
    }
  }
  const auto corpus = ballast::fuzz::seeds();
  if (!corpus_dir.empty()) {
    std::filesystem::create_directories(corpus_dir);
    for (std::size_t i = 0; i < corpus.size(); ++i) {
      std::ofstream out(std::filesystem::path(corpus_dir) / ("seed-" + std::to_string(i)), std::ios::binary);
      out.write(reinterpret_cast<const char*>(corpus[i].data()), static_cast<std::streamsize>(corpus[i].size()));
    }
    std::printf("wrote %zu seeds to %s\n", corpus.size(), corpus_dir.c_str());
    return 0;
  }
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    run(std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()));
  }
  if (corpus.empty()) {
    std::fprintf(stderr, "no seeds\n");
    return 1;
  }
  for (const auto& s : corpus) run(s);
  Rng rng{0x9E3779B97F4A7C15ULL};
  for (long i = 0; i < iterations; ++i) run(mutate(corpus, rng));
  std::printf("%zu seeds + %ld mutations: no crash\n", corpus.size(), iterations);
  return 0;
}
