// ballast-sim: scenario tools for the tank simulator (docs/scenarios.md).
//   ballast-sim show SCENARIO    plan view PNG + world PLY
//   ballast-sim check SCENARIO   validate and summarise (compartments, openings, areas, inspectable share)
//   ballast-sim list             the built-in scenarios
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "cli/options.hpp"
#include "sim/collision.hpp"
#include "sim/geometry.hpp"
#include "sim/ground_truth.hpp"
#include "sim/ray_scene.hpp"
#include "sim/render.hpp"
#include "sim/scenario.hpp"

namespace {

using namespace ballast;

const char* kSummary = "tank simulator scenarios: show a picture, check a file";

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
            << "  list             print the built-in scenarios\n\n"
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

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "ballast-sim: missing COMMAND (show, check, list) (try --help)\n";
    return 2;
  }
  const std::string command = argv[1];
  if (command == "--help" || command == "-h") return top_help("ballast-sim");
  if (command == "show") return run_show(argc - 1, argv + 1);
  if (command == "check") return run_check(argc - 1, argv + 1);
  if (command == "list") return run_list(argc - 1, argv + 1);
  if (command.rfind("-", 0) == 0) {
    std::cerr << "ballast-sim: unknown option '" << command << "' (try --help)\n";
  } else {
    std::cerr << "ballast-sim: unknown command '" << command << "' (show, check, list; try --help)\n";
  }
  return 2;
}
