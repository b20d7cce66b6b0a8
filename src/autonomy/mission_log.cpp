#include "autonomy/mission_log.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstring>

namespace ballast::autonomy {

void TrajectoryDigest::bytes(const void* data, std::size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) {
    hash_ ^= p[i];
    hash_ *= 0x100000001b3ULL;
  }
}

void TrajectoryDigest::add(TimeNs t_ns, const Pose& pose) {
  const double v[8] = {static_cast<double>(t_ns), pose.position.x(),    pose.position.y(),    pose.position.z(),
                       pose.orientation.w(),      pose.orientation.x(), pose.orientation.y(), pose.orientation.z()};
  bytes(v, sizeof v);
}

std::string TrajectoryDigest::hex() const {
  char buffer[24];
  std::snprintf(buffer, sizeof buffer, "%016" PRIx64, hash_);
  return buffer;
}

namespace {

bool mode_from_name(const char* name, mission::Mode& mode) {
  for (auto m = static_cast<std::uint8_t>(mission::Mode::kIdle); m <= static_cast<std::uint8_t>(mission::Mode::kDone);
       ++m) {
    if (std::strcmp(mission::to_string(static_cast<mission::Mode>(m)), name) == 0) {
      mode = static_cast<mission::Mode>(m);
      return true;
    }
  }
  return false;
}

}  // namespace

void MissionRecorder::read_earlier_log(const std::filesystem::path& dir) {
  double last_s = 0.0;
  std::ifstream path(dir / "path.csv");
  std::string line;
  bool header = true;
  while (std::getline(path, line)) {
    if (header) {
      header = false;
      continue;
    }
    TrackPoint p;
    double t_s = 0.0;
    double yaw = 0.0;
    char mode[32] = {};
    int compartment = -1;
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf,%lf,%lf,%31[^,],%d", &t_s, &p.position.x(), &p.position.y(),
                    &p.position.z(), &yaw, mode, &compartment) != 7 ||
        !std::isfinite(t_s) || !p.position.allFinite() || !mode_from_name(mode, p.mode)) {
      ++skipped_rows_;
      continue;
    }
    p.t_ns = seconds_to_ns(t_s);
    p.yaw_rad = yaw;
    p.compartment = compartment;
    track_.push_back(p);
    last_s = std::max(last_s, t_s);
  }
  std::ifstream events(dir / "events.jsonl");
  while (std::getline(events, line)) {
    double t_s = 0.0;
    if (std::sscanf(line.c_str(), "{\"t_s\":%lf", &t_s) == 1 && std::isfinite(t_s)) {
      last_s = std::max(last_s, t_s);
    } else {
      ++skipped_rows_;
    }
  }
  clock_offset_ns_ = seconds_to_ns(std::ceil(last_s) + 1.0);
}

Result<std::unique_ptr<MissionRecorder>> MissionRecorder::open(const std::filesystem::path& dir,
                                                               const Pose& body_to_camera, bool append,
                                                               std::FILE* progress, bool progress_is_terminal) {
  std::unique_ptr<MissionRecorder> r(new MissionRecorder());
  r->track_.reserve(1 << 16);
  if (append) r->read_earlier_log(dir);
  const auto mode = append ? std::ios::app : std::ios::trunc;
  r->events_out_.open(dir / "events.jsonl", std::ios::out | mode);
  r->path_out_.open(dir / "path.csv", std::ios::out | mode);
  r->cameras_out_.open(dir / "cameras.csv", std::ios::out | mode);
  if (!r->events_out_ || !r->path_out_ || !r->cameras_out_) {
    return Error{(dir / "events.jsonl").string() + ": cannot open the mission log for writing"};
  }
  if (!append) {
    r->path_out_ << "t_s,x_m,y_m,z_m,yaw_rad,mode,compartment\n";
    r->cameras_out_ << "t_s,x_m,y_m,z_m,qw,qx,qy,qz\n";
  }
  r->body_to_camera_ = body_to_camera;
  r->progress_ = progress;
  r->terminal_ = progress_is_terminal;
  return r;
}

MissionRecorder::~MissionRecorder() {
  events_out_.flush();
  path_out_.flush();
  cameras_out_.flush();
}

void MissionRecorder::on_event(const MissionEvent& event) {
  ++events_;
  // Quotes and backslashes in the detail are escaped; the detail is plain ASCII otherwise.
  std::string detail;
  for (const char c : event.detail) {
    if (c == '"' || c == '\\') detail.push_back('\\');
    detail.push_back(c);
  }
  char head[96];
  const TimeNs t_ns = event.stamp_ns + clock_offset_ns_;
  std::snprintf(head, sizeof head, "{\"t_s\":%.3f,\"kind\":\"", ns_to_seconds(t_ns));
  events_out_ << head << event.kind << "\",\"detail\":\"" << detail << '"';
  if (!event.json.empty()) events_out_ << ',' << event.json;
  events_out_ << "}\n";
  events_out_.flush();
  if (progress_ != nullptr && !terminal_ && event.kind != "transition" && event.kind != "gvi_plan") {
    std::fprintf(progress_, "[%8.1f s] %s: %s\n", ns_to_seconds(t_ns), event.kind.c_str(), event.detail.c_str());
  }
}

void MissionRecorder::on_tick(TimeNs sim_ns, const Pose& true_pose, mission::Mode mode, std::int32_t compartment) {
  const TimeNs now_ns = sim_ns + clock_offset_ns_;  // the mission's clock across resumed runs
  digest_.add(now_ns, true_pose);
  if (now_ns < next_sample_ns_) return;
  next_sample_ns_ = now_ns + 100 * kNsPerMs;
  const double yaw = true_pose.yaw_rad();
  track_.push_back({now_ns, true_pose.position, yaw, mode, compartment});
  char line[160];
  std::snprintf(line, sizeof line, "%.2f,%.4f,%.4f,%.4f,%.4f,%s,%d\n", ns_to_seconds(now_ns), true_pose.position.x(),
                true_pose.position.y(), true_pose.position.z(), yaw, mission::to_string(mode), compartment);
  path_out_ << line;
  const Pose camera = true_pose.compose(body_to_camera_);
  std::snprintf(line, sizeof line, "%.2f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.5f\n", ns_to_seconds(now_ns),
                camera.position.x(), camera.position.y(), camera.position.z(), camera.orientation.w(),
                camera.orientation.x(), camera.orientation.y(), camera.orientation.z());
  cameras_out_ << line;
  if (now_ns >= next_flush_ns_) {
    next_flush_ns_ = now_ns + kNsPerS;
    path_out_.flush();
    cameras_out_.flush();
  }
}

void MissionRecorder::on_progress(const MissionProgress& p) {
  if (progress_ == nullptr) return;
  if (!terminal_ && p.sim_ns < next_plain_ns_) return;
  next_plain_ns_ = p.sim_ns + 30 * kNsPerS;
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  const double sim_s = ns_to_seconds(p.sim_ns);  // this run's: the speed-up is this run's
  const double coverage = coverage_probe_ ? coverage_probe_() : std::nan("");
  char line[256];
  std::snprintf(line, sizeof line,
                "sim %7.1f s | compartment %zu/%zu inspected, in #%d | %-17s | coverage %5.1f %% | battery %3.0f %% "
                "| sortie %u | %.1fx real time",
                ns_to_seconds(p.sim_ns + clock_offset_ns_), p.compartments_inspected, p.compartments_total,
                p.compartment + 1, mission::to_string(p.mode), 100.0 * coverage, 100.0 * p.battery_fraction, p.sortie,
                wall_s > 0 ? sim_s / wall_s : 0.0);
  if (terminal_) {
    std::fprintf(progress_, "\r%s\033[K", line);
    line_open_ = true;
  } else {
    std::fprintf(progress_, "%s\n", line);
  }
  std::fflush(progress_);
}

void MissionRecorder::finish_progress() {
  if (line_open_ && progress_ != nullptr) std::fputc('\n', progress_);
  line_open_ = false;
}

}  // namespace ballast::autonomy
