// ballast-sim: scenario tools for the tank simulator (docs/scenarios.md).
//   ballast-sim show SCENARIO    plan view PNG + world PLY
//   ballast-sim check SCENARIO   validate and summarise (compartments, openings, areas, inspectable share)
//   ballast-sim list             the built-in scenarios
//   ballast-sim random --seed N  a random layout of our own as scenario YAML (sim/random_layout.hpp)
//   ballast-sim serve --scenario NAME [wires]   serve a scenario on the wires for HIL (docs/interfaces.md)
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "cli/options.hpp"
#include "sim/collision.hpp"
#include "sim/geometry.hpp"
#include "sim/ground_truth.hpp"
#include "sim/random_layout.hpp"
#include "sim/ray_scene.hpp"
#include "sim/render.hpp"
#include "sim/scenario.hpp"
#include "sim/serve.hpp"

namespace {

using namespace ballast;

const char* kSummary = "tank simulator scenarios: show a picture, check a file, serve one on the wires";

std::string builtin_list() {
  std::string out;
  for (const auto& n : sim::builtin_scenario_names()) out += (out.empty() ? "" : ", ") + n;
  return out.empty() ? "(none found in " + sim::builtin_scenario_dir().string() + ")" : out;
}

int top_help(const char* program) {
  std::cout << program << " — " << kSummary << "\n\nUsage: " << program << " COMMAND [options] SCENARIO\n\n"
            << "Commands:\n"
            << "  show SCENARIO    write a plan-view PNG and a PLY of the world\n"
            << "  check SCENARIO   validate the file and print its summary (areas, inspectable share)\n"
            << "  list             print the built-in scenarios\n"
            << "  random           write a random layout of our own as scenario YAML (--seed N)\n"
            << "  serve            serve a scenario on the wires (Ouster UDP, VN-100 pty, MAVLink UDP, DroneCAN)\n\n"
            << "SCENARIO is a built-in name (" << builtin_list() << ") or a path to a YAML file.\n"
            << "Each command answers --help.\n";
  return 0;
}

sim::Scenario* load_or_report(const cli::Options& options, const std::string& name, sim::Scenario& storage) {
  auto scenario = sim::load_scenario(sim::resolve_scenario(name));
  if (!scenario.ok()) {
    std::cerr << scenario.error().message << "\n";
    options.error("scenario '" + name + "' is invalid (problems above)");
    return nullptr;
  }
  storage = std::move(scenario).value();
  return &storage;
}

int run_show(int argc, const char* const* argv) {
  cli::Options options("ballast-sim show", "write a plan-view PNG and a PLY mesh of a scenario's world",
                       "[options] SCENARIO");
  options.positional("SCENARIO", "built-in name or YAML path")
      .value("out", "DIR", "output folder", "out/<scenario>")
      .value("pixels-per-m", "N", "plan scale, 0 = automatic", "0");
  switch (options.parse(argc, argv)) {
    case cli::Options::Outcome::kExitOk:
      return 0;
    case cli::Options::Outcome::kExitError:
      return 2;
    case cli::Options::Outcome::kRun:
      break;
  }
  sim::Scenario storage;
  const sim::Scenario* s = load_or_report(options, options.positionals()[0], storage);
  if (s == nullptr) return 1;
  const auto ppm = options.get_double("pixels-per-m");
  if (!ppm || (*ppm != 0 && (*ppm < 5 || *ppm > 400))) {
    options.error("--pixels-per-m must be 0 (automatic) or a number in [5, 400]");
    return 2;
  }
  auto world = sim::build_world(*s);
  if (!world.ok()) {
    options.error(world.error().message);
    return 1;
  }
  const std::filesystem::path out =
      options.has("out") ? std::filesystem::path(options.get("out")) : std::filesystem::path("out") / s->name;
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) {
    options.error("cannot create " + out.string() + ": " + ec.message());
    return 1;
  }
  const auto png = out / (s->name + "_plan.png");
  const auto ply = out / (s->name + "_world.ply");
  if (auto st = sim::write_plan_png(*s, *world, png, {*ppm}); !st.ok()) {
    options.error(st.error().message);
    return 1;
  }
  if (auto st = sim::write_world_ply(*world, ply); !st.ok()) {
    options.error(st.error().message);
    return 1;
  }
  std::cout << "wrote " << png.string() << "\nwrote " << ply.string() << " (" << world->triangles().size()
            << " triangles)\n";
  return 0;
}

int run_random(int argc, const char* const* argv) {
  cli::Options options("ballast-sim random",
                       "write a random tank layout of our own as scenario YAML: 2-6 compartments of unequal sizes, "
                       "manholes and large openings joining all of them, structure, priors off by up to 0.3 m / "
                       "10 % (docs/scenarios.md \"Random layouts\")",
                       "[options]");
  options.value("seed", "N", "layout seed (same seed, same file)", "1")
      .value("out", "FILE", "write here instead of standard output", "");
  switch (options.parse(argc, argv)) {
    case cli::Options::Outcome::kExitOk:
      return 0;
    case cli::Options::Outcome::kExitError:
      return 2;
    case cli::Options::Outcome::kRun:
      break;
  }
  const auto seed = options.get_int("seed");
  if (!seed || *seed < 0 || static_cast<std::uint64_t>(*seed) > sim::kMaxRandomLayoutSeed) {
    options.error("--seed must be an integer in [0, 9e15] (a scenario's seed)");
    return 2;
  }
  const std::string yaml = sim::random_layout_yaml(static_cast<std::uint64_t>(*seed));
  // What is written must load: a layout the simulator refuses is the generator's bug, said as such.
  if (auto parsed = sim::parse_scenario(yaml, "random layout " + std::to_string(*seed)); !parsed.ok()) {
    std::cerr << parsed.error().message << "\n";
    options.error("the random layout of seed " + std::to_string(*seed) + " does not validate (a generator bug)");
    return 1;
  }
  const std::string out = options.get("out");
  if (out.empty()) {
    std::cout << yaml;
    return 0;
  }
  std::ofstream file(out, std::ios::binary);
  file << yaml;
  file.close();
  if (!file) {
    options.error("cannot write " + out);
    return 1;
  }
  std::cout << "wrote " << out << "\n";
  return 0;
}

int run_check(int argc, const char* const* argv) {
  cli::Options options("ballast-sim check", "validate a scenario and print its summary", "[options] SCENARIO");
  options.positional("SCENARIO", "built-in name or YAML path")
      .flag("no-inspectable", "skip the inspectable-set computation")
      .value("cache", "DIR", "inspectable-set cache folder (\"\" disables)", sim::default_cache_dir().string());
  switch (options.parse(argc, argv)) {
    case cli::Options::Outcome::kExitOk:
      return 0;
    case cli::Options::Outcome::kExitError:
      return 2;
    case cli::Options::Outcome::kRun:
      break;
  }
  sim::Scenario storage;
  const sim::Scenario* s = load_or_report(options, options.positionals()[0], storage);
  if (s == nullptr) return 1;
  std::printf("scenario %s (%s): valid\n", s->name.c_str(), s->file.string().c_str());
  std::printf("compartments: %zu\n", s->compartments.size());
  for (const auto& c : s->compartments) {
    const Eigen::Vector3d centre = c.interior.centre();
    const Eigen::Vector3d size = c.interior.size();
    std::printf("  %-6s centre [%.2f, %.2f, %.2f] m  size %.2f x %.2f x %.2f m  plate %.3f m\n", c.id.c_str(),
                centre.x(), centre.y(), centre.z(), size.x(), size.y(), size.z(), c.plate_thickness_m);
  }
  std::printf("openings: %zu\n", s->openings.size());
  for (const auto& o : s->openings) {
    std::printf("  %-7s %s-%s  %.2f x %.2f m  sill %.2f m  corner r %.2f m  centre [%.2f, %.2f, %.2f]\n",
                o.kind == sim::OpeningKind::kManhole ? "manhole" : "large", s->compartments[o.a].id.c_str(),
                s->compartments[o.b].id.c_str(), o.width_m, o.height_m, o.sill_m, o.corner_radius_m, o.centre_m.x(),
                o.centre_m.y(), o.centre_m.z());
  }
  auto world = sim::build_world(*s);
  if (!world.ok()) {
    options.error(world.error().message);
    return 1;
  }
  auto scene = sim::RayScene::create(*world);
  if (!scene.ok()) {
    options.error(scene.error().message);
    return 1;
  }
  const sim::CollisionWorld collision(*world);
  const auto samples = sim::SurfaceSamples::build(*s, *world, collision);
  std::printf("world: %zu pieces, %zu triangles, %zu surface samples (%.0f per m2)\n", world->pieces().size(),
              world->triangles().size(), samples.size(), s->ground_truth.sample_density_per_m2);
  sim::InspectableSet inspectable;
  double seconds = 0;
  if (!options.has("no-inspectable")) {
    const auto t0 = std::chrono::steady_clock::now();
    auto set = sim::inspectable_set(*s, *world, samples, **scene, collision, options.get("cache"));
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!set.ok()) {
      options.error(set.error().message);
      return 1;
    }
    inspectable = std::move(set).value();
  }
  const sim::CoverageReport report = sim::coverage_report(samples, inspectable.inspectable, {});
  std::printf("surface by label (visible surface; V_C = surfaces to inspect):\n");
  std::printf("  %-13s %10s %10s %12s\n", "label", "area m2", "V_C m2", "inspectable");
  for (std::size_t l = 0; l < sim::kLabelCount; ++l) {
    const auto& c = report.by_label[l];
    if (c.area_m2 <= 0) continue;
    std::printf("  %-13s %10.2f %10.2f %11.1f%%\n", sim::label_name(static_cast<sim::Label>(l)), c.area_m2,
                c.vc_area_m2, c.vc_area_m2 > 0 ? 100.0 * c.inspectable_m2 / c.vc_area_m2 : 0.0);
  }
  if (options.has("no-inspectable")) {
    std::printf("V_C: %.2f m2 (inspectable set not computed)\n", report.vc_area_m2);
  } else {
    std::printf("V_C: %.2f m2, inspectable %.2f m2 (%.1f%%) under the %.2f m height cap, delta_max %.2f m\n",
                report.vc_area_m2, report.vc_inspectable_m2, 100.0 * report.inspectable_share(),
                s->mission.max_flight_height_m, s->mission.delta_max_m);
    std::printf("inspectable set: %s %s (%.2f s)\n", inspectable.from_cache ? "loaded from" : "computed, cached in",
                inspectable.cache_file.empty() ? "(no cache)" : inspectable.cache_file.string().c_str(), seconds);
  }
  return 0;
}

int run_list(int argc, const char* const* argv) {
  cli::Options options("ballast-sim list", "print the built-in scenarios", "");
  switch (options.parse(argc, argv)) {
    case cli::Options::Outcome::kExitOk:
      return 0;
    case cli::Options::Outcome::kExitError:
      return 2;
    case cli::Options::Outcome::kRun:
      break;
  }
  for (const auto& n : sim::builtin_scenario_names()) {
    std::cout << n << "  " << (sim::builtin_scenario_dir() / (n + ".yaml")).string() << "\n";
  }
  return 0;
}

// SIGINT/SIGTERM: the serve loop looks at this flag every tick (a lock-free atomic store is
// async-signal-safe).
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

void on_stop_signal(int /*signal*/) { g_stop.store(true, std::memory_order_relaxed); }

int run_serve(int argc, const char* const* argv) {
  cli::Options options("ballast-sim serve",
                       "serve a scenario on the wires the flight computer's drivers read, from one simulated state",
                       "--scenario NAME [options]");
  options.value("scenario", "NAME", "built-in name or YAML path (required)")
      .value("ouster-udp", "HOST:PORT", "send Ouster lidar packets to HOST:PORT (the sensor's udp_dest:udp_port_lidar)")
      .value("ouster-imu-port", "PORT", "send the Ouster IMU packets to HOST:PORT, 0 = none", "7503")
      .value("ouster-format", "FORMAT", "lidar packet profile: legacy or rng19 (RNG19_RFL8_SIG16_NIR16)", "legacy")
      .value("ouster-metadata", "FILE", "write the served sensor's metadata JSON to FILE")
      .value("imu-pty", "LINK", "serve a VN-100 on a new pseudo-terminal and symlink LINK to it (- = no link)")
      .value("mavlink-udp", "[ADDR:]PORT", "serve a PX4-like autopilot (MAVLink 2) on UDP PORT (PX4 SITL: 14580)")
      .value("can", "BUS",
             "serve the DroneCAN power module on local:PATH (a local bus socket) or a SocketCAN "
             "interface such as vcan0")
      .value("speed", "X", "simulated seconds per wall-clock second, 0.05 … 20", "1")
      .value("seconds", "S", "stop after S simulated seconds, 0 = run until SIGINT/SIGTERM", "0")
      .value("status-period", "S", "seconds between status lines (wall clock), 0 = none", "1")
      .epilog(
          "At least one wire is required. Every device stamps with simulated time since the start.\n"
          "The vehicle holds its start pose until the autopilot is armed in OFFBOARD; then it tracks the\n"
          "SET_POSITION_TARGET_LOCAL_NED setpoints (local NED = the scenario's world frame, z down).\n\n"
          "Example:\n"
          "  ballast-sim serve --scenario sim18 --ouster-udp 127.0.0.1:7502 --ouster-metadata /tmp/os0.json \\\n"
          "      --imu-pty /tmp/vn100 --mavlink-udp 14580 --can local:/tmp/ballast-can");
  switch (options.parse(argc, argv)) {
    case cli::Options::Outcome::kExitOk:
      return 0;
    case cli::Options::Outcome::kExitError:
      return 2;
    case cli::Options::Outcome::kRun:
      break;
  }
  if (!options.has("scenario")) {
    options.error("--scenario NAME is required");
    return 2;
  }
  sim::ServeConfig config;
  if (options.has("ouster-udp")) {
    auto destination = sim::parse_host_port(options.get("ouster-udp"));
    if (!destination.ok()) {
      options.error("--ouster-udp: " + destination.error().message);
      return 2;
    }
    sim::ServeOuster o;
    o.lidar_destination = destination.value();
    const auto imu_port = options.get_int("ouster-imu-port");
    if (!imu_port) return 2;
    if (*imu_port < 0 || *imu_port > 65535) {
      options.error("--ouster-imu-port must be 0 … 65535");
      return 2;
    }
    o.imu_port = static_cast<std::uint16_t>(*imu_port);
    const std::string format = options.get("ouster-format");
    if (format == "legacy") {
      o.profile = drivers::ouster::LidarProfile::kLegacy;
    } else if (format == "rng19") {
      o.profile = drivers::ouster::LidarProfile::kRng19Rfl8Sig16Nir16;
    } else {
      options.error("--ouster-format must be legacy or rng19, not '" + format + "'");
      return 2;
    }
    o.metadata_out = options.get("ouster-metadata");
    config.ouster = o;
  } else if (options.has("ouster-metadata") || options.has("ouster-format") || options.has("ouster-imu-port")) {
    options.error("the --ouster-* options need --ouster-udp HOST:PORT");
    return 2;
  }
  if (options.has("imu-pty")) {
    sim::ServeVn100 v;
    const std::string link = options.get("imu-pty");
    if (link.empty()) {
      options.error("--imu-pty needs a link path (or - for none)");
      return 2;
    }
    if (link != "-") v.link = link;
    config.vn100 = v;
  }
  if (options.has("mavlink-udp")) {
    sim::ServeMavlink m;
    std::string text = options.get("mavlink-udp");
    if (const auto colon = text.rfind(':'); colon != std::string::npos) {
      m.bind_address = text.substr(0, colon);
      text = text.substr(colon + 1);
    }
    char* end = nullptr;
    const long port = text.empty() ? -1 : std::strtol(text.c_str(), &end, 10);
    if (end == nullptr || *end != '\0' || port < 1 || port > 65535) {
      options.error("--mavlink-udp: '" + options.get("mavlink-udp") + "' is not [ADDR:]PORT with PORT 1 … 65535");
      return 2;
    }
    m.port = static_cast<std::uint16_t>(port);
    config.mavlink = m;
  }
  if (options.has("can")) {
    sim::ServeCan c;
    const std::string bus = options.get("can");
    if (bus.rfind("local:", 0) == 0) {
      c.kind = sim::ServeCan::Kind::kLocal;
      c.target = bus.substr(6);
    } else {
      c.kind = sim::ServeCan::Kind::kSocketCan;
      c.target = bus;
    }
    const bool bad_interface = c.kind == sim::ServeCan::Kind::kSocketCan &&
                               (c.target.size() >= 16 || c.target.find('/') != std::string::npos);  // IFNAMSIZ
    if (c.target.empty() || bad_interface) {
      options.error("--can must be local:PATH or an interface name such as vcan0, not '" + bus + "'");
      return 2;
    }
    config.can = c;
  }
  if (!config.ouster && !config.vn100 && !config.mavlink && !config.can) {
    options.error("nothing to serve: give at least one of --ouster-udp, --imu-pty, --mavlink-udp, --can");
    return 2;
  }
  const auto speed = options.get_double("speed");
  const auto seconds = options.get_double("seconds");
  const auto status = options.get_double("status-period");
  if (!speed || !seconds || !status) return 2;
  if (!(*speed >= 0.05 && *speed <= 20)) {
    options.error("--speed must be in [0.05, 20]");
    return 2;
  }
  if (!(*seconds >= 0 && *seconds <= 1e6)) {
    options.error("--seconds must be in [0, 1e6]");
    return 2;
  }
  if (!(*status >= 0 && *status <= 3600)) {
    options.error("--status-period must be in [0, 3600]");
    return 2;
  }
  config.speed = *speed;
  config.duration_ns = seconds_to_ns(*seconds);
  config.status_period_ns = seconds_to_ns(*status);

  sim::Scenario storage;
  const sim::Scenario* s = load_or_report(options, options.get("scenario"), storage);
  if (s == nullptr) return 1;
  // Line-buffered: a supervisor (or a test) reading the pipe sees each line as it is printed.
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  auto server = sim::WireServer::create(*s, config);
  if (!server.ok()) {
    options.error(server.error().message);
    return 1;
  }
  if (!server.value()->can_skipped().empty())
    std::cerr << "ballast-sim serve: " << server.value()->can_skipped() << "\n";
  std::printf("ballast-sim serve: %s", server.value()->description().c_str());
  std::printf("serving (SIGINT or SIGTERM stops)\n");
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: clock_nanosleep returns EINTR and the loop sees the flag at once
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
  server.value()->run(g_stop);
  std::printf("ballast-sim serve: stopped%s\n", g_stop.load() ? " by signal" : " (time served)");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "ballast-sim: missing COMMAND (show, check, list, random, serve) (try --help)\n";
    return 2;
  }
  const std::string command = argv[1];
  if (command == "--help" || command == "-h") return top_help("ballast-sim");
  if (command == "show") return run_show(argc - 1, argv + 1);
  if (command == "check") return run_check(argc - 1, argv + 1);
  if (command == "list") return run_list(argc - 1, argv + 1);
  if (command == "random") return run_random(argc - 1, argv + 1);
  if (command == "serve") return run_serve(argc - 1, argv + 1);
  if (command.rfind("-", 0) == 0) {
    std::cerr << "ballast-sim: unknown option '" << command << "' (try --help)\n";
  } else {
    std::cerr << "ballast-sim: unknown command '" << command << "' (show, check, list, random, serve; try --help)\n";
  }
  return 2;
}
