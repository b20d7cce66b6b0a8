// Fuzz target: a mission checkpoint (`ballast-mission --resume DIR`: DIR/checkpoint/state.json, map.bin and
// seen.bin). The input's first byte picks the file it replaces (0: state.json, 1: map.bin, 2: seen.bin; the
// other two are a valid checkpoint's); the rest is that file. A damaged checkpoint must be refused with a
// message naming the checkpoint's file — never crash, hang, size a vector or the map from a corrupt count, or
// load numbers the mission cannot fly with.
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>
#include <vector>

#include <unistd.h>

#include "autonomy/checkpoint.hpp"
#include "fuzz_target.hpp"
#include "mission/map/voxel_map.hpp"
#include "tests/support/checkpoint_example.hpp"

namespace {

namespace fs = std::filesystem;

constexpr std::array<const char*, 3> kFiles = {"state.json", "map.bin", "seen.bin"};

/// This process's scratch directory, with a valid checkpoint's three files as bytes.
struct Scratch {
  fs::path dir;
  std::array<std::vector<std::uint8_t>, 3> valid;
};

const Scratch& scratch() {
  static const Scratch s = [] {
    Scratch out;
    out.dir = fs::temp_directory_path() / ("ballast-fuzz-checkpoint-" + std::to_string(::getpid()));
    static fs::path to_remove;
    to_remove = out.dir;
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(to_remove, ec);
    });
    auto map = ballast::map::VoxelMap::create(ballast::test::checkpoint_map_config());
    if (!map.ok()) __builtin_trap();
    for (ballast::map::VoxelIndex v = 0; v < map->voxel_count(); v += 97) map->set_log_odds(v, v % 2 ? 2.0f : -1.5f);
    map->mark_seen(97, 0.8);
    const std::vector<float> seen = {0.5f, 1.2f, -1.0f, 3.0f};
    if (!ballast::autonomy::write_checkpoint(out.dir, ballast::test::checkpoint_example(), *map, seen).ok())
      __builtin_trap();
    for (std::size_t k = 0; k < kFiles.size(); ++k) {
      const fs::path file = out.dir / "checkpoint" / kFiles[k];
      std::error_code ec;
      out.valid[k].resize(static_cast<std::size_t>(fs::file_size(file, ec)));
      std::ifstream in(file, std::ios::binary);
      if (ec ||
          !in.read(reinterpret_cast<char*>(out.valid[k].data()), static_cast<std::streamsize>(out.valid[k].size()))) {
        __builtin_trap();
      }
    }
    return out;
  }();
  return s;
}

void write(const fs::path& file, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const Scratch& s = scratch();
  const std::size_t replaced = data[0] % kFiles.size();
  for (std::size_t k = 0; k < kFiles.size(); ++k) {
    const fs::path file = s.dir / "checkpoint" / kFiles[k];
    if (k == replaced) {
      write(file, data + 1, size - 1);
    } else {
      write(file, s.valid[k].data(), s.valid[k].size());
    }
  }
  auto map = ballast::map::VoxelMap::create(ballast::test::checkpoint_map_config());
  if (!map.ok()) __builtin_trap();
  std::vector<float> seen;
  auto c = ballast::autonomy::read_checkpoint(s.dir, &*map, &seen);
  if (!c.ok()) {
    if (c.error().message.find("checkpoint") == std::string::npos) __builtin_trap();  // names the file
    return 0;
  }
  // What was accepted is something the mission can resume from.
  if (!(c->resolution_m >= ballast::autonomy::kMinMapResolutionM &&
        c->resolution_m <= ballast::autonomy::kMaxMapResolutionM) ||
      c->sortie < 1 || !std::isfinite(c->mission_time_s) || c->mission_time_s < 0.0 || c->states.empty() ||
      c->compartment_seconds.size() != c->states.size()) {
    __builtin_trap();
  }
  for (const auto& p : c->passages) {
    if (p.from >= c->states.size() || p.to >= c->states.size() || !std::isfinite(p.flown_s) || p.flown_s < 0.0) {
      __builtin_trap();
    }
    if (!p.open && (p.through.size() < 2 || !(p.opening.width_m > 0.0) || !p.opening.normal_enu.allFinite())) {
      __builtin_trap();
    }
  }
  for (const auto& w : c->walls_without_manhole) {
    if (w[0] >= c->states.size() || w[1] >= c->states.size()) __builtin_trap();
  }
  for (ballast::map::VoxelIndex v = 0; v < map->voxel_count(); ++v) {
    if (!std::isfinite(map->log_odds(v))) __builtin_trap();
  }
  if (seen.size() > (1U << 20)) __builtin_trap();  // only what the file held: a few bytes here
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  std::vector<std::vector<std::uint8_t>> out;
  const Scratch& s = scratch();
  for (std::size_t k = 0; k < kFiles.size(); ++k) {
    std::vector<std::uint8_t> v{static_cast<std::uint8_t>(k)};
    v.insert(v.end(), s.valid[k].begin(), s.valid[k].end());
    out.push_back(std::move(v));
  }
  return out;
}
