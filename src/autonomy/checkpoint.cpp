#include "autonomy/checkpoint.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>

#include <nlohmann/json.hpp>

namespace ballast::autonomy {

namespace {

// Version 2 (session 16) adds each voxel's camera face marks (VoxelMap::seen_faces: λ_C counts through them);
// version 1 is still read, without them.
constexpr char kMapMagic[8] = {'B', 'L', 'S', 'T', 'M', 'A', 'P', '2'};
constexpr char kMapMagicV1[8] = {'B', 'L', 'S', 'T', 'M', 'A', 'P', '1'};
constexpr char kSeenMagic[8] = {'B', 'L', 'S', 'T', 'S', 'E', 'E', '1'};

}  // namespace

const char* compartment_state_name(mission::CompartmentState s) {
  switch (s) {
    case mission::CompartmentState::kUnvisited:
      return "unvisited";
    case mission::CompartmentState::kExplored:
      return "explored";
    case mission::CompartmentState::kInspected:
      return "inspected";
    case mission::CompartmentState::kUnreachable:
      return "unreachable";
    case mission::CompartmentState::kInspectionFailed:
      return "inspection_failed";
  }
  return "?";
}

namespace {

bool state_from(const std::string& s, mission::CompartmentState* out) {
  for (const auto c : {mission::CompartmentState::kUnvisited, mission::CompartmentState::kExplored,
                       mission::CompartmentState::kInspected, mission::CompartmentState::kUnreachable,
                       mission::CompartmentState::kInspectionFailed}) {
    if (s == compartment_state_name(c)) {
      *out = c;
      return true;
    }
  }
  return false;
}

Status replace(const std::filesystem::path& tmp, const std::filesystem::path& file) {
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) return Error{file.string() + ": cannot replace: " + ec.message()};
  return {};
}

template <typename T>
void put(std::ofstream& out, const T& v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}
template <typename T>
bool get(std::ifstream& in, T& v) {
  return static_cast<bool>(in.read(reinterpret_cast<char*>(&v), sizeof v));
}

// The string and bool conversions, and the walls, are kept out of read_checkpoint: inlined there, g++ 12 at -O2
// reports a "potential null pointer dereference" inside nlohmann's is_string / is_boolean (-Wnull-dereference,
// a false positive that comes and goes with how much of read_checkpoint it inlines).
[[gnu::noinline]] std::string string_of(const nlohmann::json& v) { return v.get<std::string>(); }
[[gnu::noinline]] std::string text_of(const nlohmann::json& object, const char* key) {
  const auto it = object.find(key);
  return it != object.end() && it->is_string() ? it->get<std::string>() : std::string();
}
[[gnu::noinline]] bool flag_of(const nlohmann::json& object, const char* key) {
  const auto it = object.find(key);
  return it != object.end() && it->get<bool>();
}
// Absent before 2026-12-22 (true, none): those walls may be looked at again.
[[gnu::noinline]] bool read_walls(const nlohmann::json& state, std::size_t compartments,
                                  std::vector<std::array<std::size_t, 2>>& out) {
  const auto it = state.find("walls_without_manhole");
  if (it == state.end()) return true;
  const nlohmann::json& walls = *it;
  if (!walls.is_array()) return false;
  for (const auto& w : walls) {
    if (!w.is_array() || w.size() != 2 || !w[0].is_number_unsigned() || !w[1].is_number_unsigned()) return false;
    const std::array<std::size_t, 2> wall{w[0].get<std::size_t>(), w[1].get<std::size_t>()};
    if (wall[0] >= compartments || wall[1] >= compartments || wall[0] == wall[1]) return false;
    out.push_back(wall);
  }
  return true;
}

// Guidance's path capacity (GuidanceConfig::max_waypoints' default): a longer rest could not be flown.
constexpr std::size_t kMaxRestWaypoints = 8192;

// "gvi_flights" and "gvi_remainders" (absent: none flown, none cut). Each remainder is a list of waypoints
// [x, y, z, yaw, yaw_mode (0 along the path, 1 fixed), max_speed, stop (0/1), dwell, blend_tolerance].
[[gnu::noinline]] std::string read_gvi_progress(const nlohmann::json& state, std::size_t compartments,
                                                std::vector<std::uint32_t>& flights,
                                                std::vector<mission::Path>& remainders) {
  flights.assign(compartments, 0);
  remainders.assign(compartments, {});
  if (const auto it = state.find("gvi_flights"); it != state.end()) {
    if (!it->is_array() || it->size() != compartments) return "gvi_flights: expected one count per compartment";
    for (std::size_t c = 0; c < compartments; ++c) {
      if (!(*it)[c].is_number_unsigned() || (*it)[c].get<std::uint64_t>() > 0xFFFFFFFFULL) {
        return "gvi_flights: each must be a count in [0, 4294967295]";
      }
      flights[c] = static_cast<std::uint32_t>((*it)[c].get<std::uint64_t>());
    }
  }
  if (const auto it = state.find("gvi_remainders"); it != state.end()) {
    if (!it->is_array() || it->size() != compartments) return "gvi_remainders: expected one path per compartment";
    for (std::size_t c = 0; c < compartments; ++c) {
      const nlohmann::json& path = (*it)[c];
      if (!path.is_array() || path.size() == 1 || path.size() > kMaxRestWaypoints) {
        return "gvi_remainders[" + std::to_string(c) + "]: expected [] or 2 to " + std::to_string(kMaxRestWaypoints) +
               " waypoints";
      }
      for (const auto& w : path) {
        const auto where = [&] {
          return "gvi_remainders[" + std::to_string(c) + "][" + std::to_string(remainders[c].size()) + "]";
        };
        if (!w.is_array() || w.size() != 9 ||
            !std::all_of(w.begin(), w.end(), [](const auto& v) { return v.is_number(); })) {
          return where() + ": expected 9 numbers";
        }
        mission::Waypoint p;
        p.position_enu_m = Eigen::Vector3d(w[0].get<double>(), w[1].get<double>(), w[2].get<double>());
        p.yaw_rad = w[3].get<double>();
        const double mode = w[4].get<double>();
        p.max_speed_mps = w[5].get<double>();
        const double stop = w[6].get<double>();
        p.dwell_s = w[7].get<double>();
        p.blend_tolerance_m = w[8].get<double>();
        const auto finite_non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
        if (!p.position_enu_m.allFinite() || !std::isfinite(p.yaw_rad) || (mode != 0.0 && mode != 1.0) ||
            (stop != 0.0 && stop != 1.0) || !finite_non_negative(p.max_speed_mps) || !finite_non_negative(p.dwell_s) ||
            !finite_non_negative(p.blend_tolerance_m)) {
          return where() +
                 ": needs a finite position and yaw, a yaw mode and stop flag of 0 or 1, and a speed, dwell "
                 "and blend tolerance that are finite and >= 0";
        }
        p.yaw_mode = mode == 1.0 ? mission::YawMode::kFixed : mission::YawMode::kAlongPath;
        p.stop = stop == 1.0;
        remainders[c].push_back(p);
      }
    }
  }
  return {};
}

bool unit_vector(const Eigen::Vector3d& v) { return v.allFinite() && std::abs(v.norm() - 1.0) < 1e-3; }

/// What is wrong with the checkpoint's numbers (empty: nothing). The mission would otherwise size its map from a
/// corrupt resolution or carry a negative clock.
std::string implausible(const Checkpoint& c) {
  if (!(c.resolution_m >= kMinMapResolutionM && c.resolution_m <= kMaxMapResolutionM)) {
    char text[128];
    std::snprintf(text, sizeof text, "resolution_m must be in [%.2f, %.2f] m, got %g", kMinMapResolutionM,
                  kMaxMapResolutionM, c.resolution_m);
    return text;
  }
  if (c.gvi_passes < 1 || c.gvi_passes > 4) return "gvi_passes must be in [1, 4], got " + std::to_string(c.gvi_passes);
  if (c.map_hold_after_returns > 0xFFFF) {
    return "map_hold_after_returns must be in [0, 65535], got " + std::to_string(c.map_hold_after_returns);
  }
  if (c.sortie < 1) return "sortie must be at least 1";
  if (!std::isfinite(c.mission_time_s) || c.mission_time_s < 0.0) return "mission_time_s must be finite and >= 0";
  if (!std::isfinite(c.path_length_m) || c.path_length_m < 0.0) return "path_length_m must be finite and >= 0";
  if (c.states.empty()) return "states: no compartment";
  if (c.compartment_seconds.size() != c.states.size()) {
    return "compartment_seconds: " + std::to_string(c.compartment_seconds.size()) + " values for " +
           std::to_string(c.states.size()) + " compartments";
  }
  for (const double t : c.compartment_seconds) {
    if (!std::isfinite(t) || t < 0.0) return "compartment_seconds: each must be finite and >= 0";
  }
  return {};
}

std::string implausible(const Passage& p) {
  if (p.from == p.to) return "from and to are the same compartment";
  if (p.open) return {};  // a large opening flown as a transit: no opening, no through path
  const mission::OpeningCandidate& o = p.opening;
  if (!o.centre_enu.allFinite()) return "centre must be finite";
  if (!unit_vector(o.normal_enu) || !unit_vector(o.width_axis_enu)) return "normal and width_axis must be unit vectors";
  if (!std::isfinite(o.width_m) || o.width_m <= 0.0 || !std::isfinite(o.height_m) || o.height_m <= 0.0) {
    return "width_m and height_m must be finite and > 0";
  }
  if (p.through.size() < 2) return "through: a manhole's through path needs at least 2 waypoints";
  for (const mission::TraversalWaypoint& w : p.through) {
    if (!w.position_enu.allFinite() || !std::isfinite(w.yaw_rad) || !std::isfinite(w.speed_mps) || w.speed_mps < 0.0) {
      return "through: each waypoint needs a finite position and yaw and a speed >= 0";
    }
  }
  return {};
}

}  // namespace

Status write_checkpoint(const std::filesystem::path& dir, const Checkpoint& c, const map::VoxelMap& map,
                        const std::vector<float>& seen) {
  const std::filesystem::path ck = dir / "checkpoint";
  std::error_code ec;
  std::filesystem::create_directories(ck, ec);
  if (ec) return Error{ck.string() + ": cannot create: " + ec.message()};

  nlohmann::json j;
  j["format"] = "ballast-checkpoint-1";
  j["scenario"] = c.scenario;
  j["seed"] = c.seed;
  j["resolution_m"] = c.resolution_m;
  j["gvi_passes"] = c.gvi_passes;
  j["map_hold_after_returns"] = c.map_hold_after_returns;
  j["sortie"] = c.sortie;
  j["mission_time_s"] = c.mission_time_s;
  j["path_length_m"] = c.path_length_m;
  j["digest"] = c.digest;
  j["manholes_traversed"] = c.manholes_traversed;
  j["traversal_aborts"] = c.traversal_aborts;
  j["step_clears"] = c.step_clears;
  j["path_guard_stops"] = c.path_guard_stops;
  for (const auto s : c.states) j["states"].push_back(compartment_state_name(s));
  j["compartment_seconds"] = c.compartment_seconds;
  j["walls_without_manhole"] = nlohmann::json::array();
  for (const auto& w : c.walls_without_manhole) j["walls_without_manhole"].push_back({w[0], w[1]});
  j["gvi_flights"] = nlohmann::json::array();
  j["gvi_remainders"] = nlohmann::json::array();
  for (std::size_t k = 0; k < c.states.size(); ++k) {
    j["gvi_flights"].push_back(k < c.gvi_flights.size() ? c.gvi_flights[k] : 0U);
    nlohmann::json path = nlohmann::json::array();
    if (k < c.gvi_remainders.size()) {
      for (const mission::Waypoint& w : c.gvi_remainders[k]) {
        path.push_back({w.position_enu_m.x(), w.position_enu_m.y(), w.position_enu_m.z(), w.yaw_rad,
                        w.yaw_mode == mission::YawMode::kFixed ? 1 : 0, w.max_speed_mps, w.stop ? 1 : 0, w.dwell_s,
                        w.blend_tolerance_m});
      }
    }
    j["gvi_remainders"].push_back(std::move(path));
  }
  if (std::isfinite(c.gvi_predicted_s_per_m2)) j["gvi_predicted_s_per_m2"] = c.gvi_predicted_s_per_m2;
  j["passages"] = nlohmann::json::array();
  for (const Passage& p : c.passages) {
    nlohmann::json q;
    q["from"] = p.from;
    q["to"] = p.to;
    const auto& o = p.opening;
    q["centre"] = {o.centre_enu.x(), o.centre_enu.y(), o.centre_enu.z()};
    q["normal"] = {o.normal_enu.x(), o.normal_enu.y(), o.normal_enu.z()};
    q["width_axis"] = {o.width_axis_enu.x(), o.width_axis_enu.y(), o.width_axis_enu.z()};
    q["width_m"] = o.width_m;
    q["height_m"] = o.height_m;
    q["open"] = p.open;
    q["flown_s"] = p.flown_s;
    q["through"] = nlohmann::json::array();
    for (const auto& w : p.through) {
      q["through"].push_back({w.position_enu.x(), w.position_enu.y(), w.position_enu.z(), w.yaw_rad, w.speed_mps});
    }
    j["passages"].push_back(q);
  }
  {
    std::ofstream out(ck / "state.json.tmp");
    out << j.dump(1) << "\n";
    if (!out) return Error{(ck / "state.json.tmp").string() + ": write failed"};
  }
  {
    std::ofstream out(ck / "map.bin.tmp", std::ios::binary);
    out.write(kMapMagic, sizeof kMapMagic);
    const map::Index3& d = map.grid().dims();
    const map::Index3& o = map.grid().origin_key();
    put(out, map.grid().resolution_m());
    for (const std::int32_t v : {d.x, d.y, d.z, o.x, o.y, o.z}) put(out, v);
    std::uint64_t known = 0;
    for (map::VoxelIndex v = 0; v < map.voxel_count(); ++v) known += map.occupancy(v) != map::Occupancy::kUnknown;
    put(out, known);
    for (map::VoxelIndex v = 0; v < map.voxel_count(); ++v) {
      if (map.occupancy(v) == map::Occupancy::kUnknown) continue;
      put(out, static_cast<std::uint32_t>(v));
      put(out, map.log_odds(v));
      put(out, map.view_distance_mm(v));
      put(out, map.point_count(v));
      put(out, map.seen_faces(v));
    }
    if (!out) return Error{(ck / "map.bin.tmp").string() + ": write failed"};
  }
  {
    std::ofstream out(ck / "seen.bin.tmp", std::ios::binary);
    out.write(kSeenMagic, sizeof kSeenMagic);
    put(out, static_cast<std::uint64_t>(seen.size()));
    out.write(reinterpret_cast<const char*>(seen.data()), static_cast<std::streamsize>(seen.size() * sizeof(float)));
    if (!out) return Error{(ck / "seen.bin.tmp").string() + ": write failed"};
  }
  // The state last: a checkpoint whose state.json is new has its map and ground truth too.
  if (Status s = replace(ck / "map.bin.tmp", ck / "map.bin"); !s.ok()) return s;
  if (Status s = replace(ck / "seen.bin.tmp", ck / "seen.bin"); !s.ok()) return s;
  return replace(ck / "state.json.tmp", ck / "state.json");
}

Result<Checkpoint> read_checkpoint(const std::filesystem::path& dir, map::VoxelMap* map, std::vector<float>* seen) {
  const std::filesystem::path ck = dir / "checkpoint";
  const std::filesystem::path state_file = ck / "state.json";
  std::ifstream in(state_file);
  if (!in)
    return Error{state_file.string() + ": no checkpoint to resume from (was the mission started with --out " +
                 dir.string() + "?)"};
  Checkpoint c;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (text_of(j, "format") != "ballast-checkpoint-1") return Error{state_file.string() + ": unknown format"};
    c.scenario = string_of(j.at("scenario"));
    c.seed = j.at("seed").get<std::uint64_t>();
    c.resolution_m = j.at("resolution_m").get<double>();
    if (j.contains("gvi_passes")) c.gvi_passes = j.at("gvi_passes").get<std::uint32_t>();  // absent before session 19
    if (j.contains("map_hold_after_returns")) {
      c.map_hold_after_returns = j.at("map_hold_after_returns").get<std::uint32_t>();
    }
    c.sortie = j.at("sortie").get<std::uint32_t>();
    c.mission_time_s = j.at("mission_time_s").get<double>();
    c.path_length_m = j.at("path_length_m").get<double>();
    c.digest = j.at("digest").get<std::uint64_t>();
    c.manholes_traversed = j.at("manholes_traversed").get<std::uint32_t>();
    c.traversal_aborts = j.at("traversal_aborts").get<std::uint32_t>();
    if (j.contains("step_clears")) c.step_clears = j.at("step_clears").get<std::uint32_t>();  // absent before 2026-12
    if (j.contains("path_guard_stops")) {  // absent before session 18
      c.path_guard_stops = j.at("path_guard_stops").get<std::uint32_t>();
    }
    for (const auto& s : j.at("states")) {
      mission::CompartmentState state{};
      const std::string name = string_of(s);
      if (!state_from(name, &state)) {
        return Error{state_file.string() + ": states: unknown state '" + name + "'"};
      }
      c.states.push_back(state);
    }
    c.compartment_seconds = j.at("compartment_seconds").get<std::vector<double>>();
    if (std::string bad = implausible(c); !bad.empty()) return Error{state_file.string() + ": " + bad};
    if (std::string bad = read_gvi_progress(j, c.states.size(), c.gvi_flights, c.gvi_remainders); !bad.empty()) {
      return Error{state_file.string() + ": " + bad};
    }
    if (const auto it = j.find("gvi_predicted_s_per_m2"); it != j.end()) {  // absent before session 24: none
      if (!it->is_number() || !(it->get<double>() > 0.0) || !std::isfinite(it->get<double>())) {
        return Error{state_file.string() + ": gvi_predicted_s_per_m2: expected a positive number of seconds per m²"};
      }
      c.gvi_predicted_s_per_m2 = it->get<double>();
    }
    if (!read_walls(j, c.states.size(), c.walls_without_manhole)) {
      return Error{state_file.string() + ": walls_without_manhole: expected [from, to] pairs of two different " +
                   "compartment indices below " + std::to_string(c.states.size())};
    }
    for (const auto& q : j.at("passages")) {
      Passage p;
      p.from = q.at("from").get<std::size_t>();
      p.to = q.at("to").get<std::size_t>();
      if (p.from >= c.states.size() || p.to >= c.states.size()) {
        return Error{state_file.string() + ": passages: compartment index out of range"};
      }
      const auto v3 = [](const nlohmann::json& a) {
        return Eigen::Vector3d(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>());
      };
      p.opening.centre_enu = v3(q.at("centre"));
      p.opening.normal_enu = v3(q.at("normal"));
      p.opening.width_axis_enu = v3(q.at("width_axis"));
      p.opening.width_m = q.at("width_m").get<double>();
      p.opening.height_m = q.at("height_m").get<double>();
      p.open = flag_of(q, "open");
      // Older checkpoints have none: measured again. (Not json::value(): GCC 12 then warns of a null
      // dereference inside nlohmann's inlined string check.)
      p.flown_s = q.contains("flown_s") ? q.at("flown_s").get<double>() : 0.0;
      if (!std::isfinite(p.flown_s) || p.flown_s < 0.0) {
        return Error{state_file.string() + ": passages: flown_s must be a finite number of seconds >= 0"};
      }
      for (const auto& w : q.at("through")) {
        p.through.push_back({v3(w), w.at(3).get<double>(), w.at(4).get<double>()});
      }
      if (std::string bad = implausible(p); !bad.empty()) {
        return Error{state_file.string() + ": passages[" + std::to_string(c.passages.size()) + "]: " + bad};
      }
      c.passages.push_back(std::move(p));
    }
  } catch (const nlohmann::json::exception& e) {
    return Error{state_file.string() + ": " + e.what()};
  }
  if (map != nullptr) {
    const std::filesystem::path f = ck / "map.bin";
    std::ifstream m(f, std::ios::binary);
    char magic[8];
    double res = 0.0;
    std::int32_t g[6];
    std::uint64_t known = 0;
    if (!m || !m.read(magic, 8) || (std::memcmp(magic, kMapMagic, 8) != 0 && std::memcmp(magic, kMapMagicV1, 8) != 0) ||
        !get(m, res)) {
      return Error{f.string() + ": not a Ballast map checkpoint"};
    }
    const bool with_faces = std::memcmp(magic, kMapMagic, 8) == 0;
    for (std::int32_t& v : g) get(m, v);
    const map::Index3& d = map->grid().dims();
    const map::Index3& o = map->grid().origin_key();
    if (!get(m, known) || res != map->grid().resolution_m() || g[0] != d.x || g[1] != d.y || g[2] != d.z ||
        g[3] != o.x || g[4] != o.y || g[5] != o.z) {
      return Error{f.string() + ": the saved map's lattice differs from this run's (another scenario or --res?)"};
    }
    map->clear();
    for (std::uint64_t k = 0; k < known; ++k) {
      std::uint32_t v = 0;
      float lo = 0.0f;
      std::uint16_t view = 0, points = 0;
      std::uint8_t faces = 0;
      if (!get(m, v) || !get(m, lo) || !get(m, view) || !get(m, points) || (with_faces && !get(m, faces)) ||
          v >= map->voxel_count() || !std::isfinite(lo) || faces >= (1U << map::VoxelMap::kFaces)) {
        return Error{f.string() + ": truncated or corrupt at voxel record " + std::to_string(k)};
      }
      map->set_log_odds(v, lo);
      if (view != std::numeric_limits<std::uint16_t>::max()) map->mark_seen(v, 1e-3 * view);
      map->set_point_count(v, points);
      for (std::uint32_t face = 0; face < map::VoxelMap::kFaces; ++face) {
        if ((faces >> face & 1U) != 0) map->mark_face_seen(v, face);
      }
    }
  }
  if (seen != nullptr) {
    const std::filesystem::path f = ck / "seen.bin";
    std::ifstream s(f, std::ios::binary);
    char magic[8];
    std::uint64_t n = 0;
    if (!s || !s.read(magic, 8) || std::memcmp(magic, kSeenMagic, 8) != 0 || !get(s, n)) {
      return Error{f.string() + ": not a Ballast ground-truth checkpoint"};
    }
    // The count must be what the file holds: a corrupt one is not allowed to size the vector.
    std::error_code ec;
    const std::uintmax_t bytes = std::filesystem::file_size(f, ec);
    const std::uintmax_t header = sizeof magic + sizeof n;
    if (ec || bytes < header || n != (bytes - header) / sizeof(float) || (bytes - header) % sizeof(float) != 0) {
      return Error{f.string() + ": holds " + (ec ? std::string("?") : std::to_string(bytes)) +
                   " bytes, not the header and the " + std::to_string(n) + " distances it announces"};
    }
    seen->resize(n);
    if (!s.read(reinterpret_cast<char*>(seen->data()), static_cast<std::streamsize>(n * sizeof(float)))) {
      return Error{f.string() + ": truncated"};
    }
  }
  return c;
}

}  // namespace ballast::autonomy
