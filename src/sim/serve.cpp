#include "sim/serve.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <system_error>

#include <arpa/inet.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <time.h>

#include "drivers/autopilot/byte_link.hpp"
#include "drivers/autopilot/can_transport.hpp"
#include "drivers/autopilot/dronecan_node.hpp"
#include "drivers/io/clock.hpp"
#include "drivers/io/pty.hpp"
#include "drivers/io/serial_port.hpp"
#include "drivers/io/udp_socket.hpp"
#include "drivers/ouster/ouster_packet_writer.hpp"
#include "hil/vn100_emulator.hpp"
#include "sim/serve_can_bus.hpp"
#include "sim/serve_devices.hpp"

namespace ballast::sim {

namespace ouster = drivers::ouster;
namespace dc = drivers::dronecan;
namespace io = drivers::io;

namespace {

constexpr TimeNs kOusterImuPeriodNs = 10 * kNsPerMs;  // OS0 IMU packets at 100 Hz (Ouster manual, "IMU Data Format")
constexpr std::uint32_t kVn100Baud = 921600;          // the pty has no line rate; this is what the emulator reports
constexpr int kVn100BacklogBytes = 3072;  // unread bytes on the pty slave before they are discarded (N_TTY holds 4096)

std::string address_text(const sockaddr_in& a) {
  char host[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &a.sin_addr, host, sizeof(host));
  return std::string(host) + ":" + std::to_string(ntohs(a.sin_port));
}

const char* profile_name(ouster::LidarProfile p) {
  return p == ouster::LidarProfile::kLegacy ? "LEGACY" : "RNG19_RFL8_SIG16_NIR16";
}

}  // namespace

// ---- the opened devices ------------------------------------------------------------------------------

struct WireServer::Wires {
  // Ouster
  std::optional<ouster::SensorInfo> ouster_info;
  std::string ouster_metadata;
  std::unique_ptr<ouster::PacketWriter> writer;
  std::optional<io::UdpSocket> udp;
  sockaddr_in lidar_to{};
  sockaddr_in imu_to{};
  bool imu_packets = false;
  std::vector<std::uint8_t> packet;
  std::array<std::uint8_t, ouster::kImuPacketBytes> imu_packet{};
  std::size_t sent_columns = 0;
  TimeNs next_ouster_imu_ns = -1;
  Pose body_to_sensor;

  // VN-100
  std::unique_ptr<hil::Vn100Emulator> vn100;
  io::UniqueFd vn100_slave;  // held open: the master reads EIO while no slave is open
  std::string vn100_device;
  std::filesystem::path vn100_link;

  // MAVLink
  std::optional<drivers::autopilot::UdpByteLink> mavlink_link;
  std::unique_ptr<hil::Px4Emulator> px4;
  std::uint64_t setpoints_seen = 0;
  bool engaged = false;

  // DroneCAN
  std::unique_ptr<dc::CanTransport> can;
  std::unique_ptr<dc::DroneCanNode> power_module;
  std::uint8_t battery_transfer_id = 0;
  TimeNs next_battery_info_ns = 0;
  BatterySpec battery_spec;

  ~Wires() {
    if (!vn100_link.empty()) {
      std::error_code ec;
      // Only our own link: a link someone re-pointed meanwhile is theirs.
      if (std::filesystem::is_symlink(vn100_link, ec) &&
          std::filesystem::read_symlink(vn100_link, ec) == vn100_device) {
        std::filesystem::remove(vn100_link, ec);
      }
    }
  }
};

WireServer::~WireServer() = default;

const ouster::SensorInfo* WireServer::ouster_info() const {
  return wires_->ouster_info ? &*wires_->ouster_info : nullptr;
}
const std::string& WireServer::ouster_metadata_json() const { return wires_->ouster_metadata; }
const std::string& WireServer::vn100_device() const { return wires_->vn100_device; }
std::uint16_t WireServer::mavlink_port() const { return wires_->mavlink_link ? wires_->mavlink_link->local_port() : 0; }
const hil::Px4Emulator* WireServer::autopilot() const { return wires_->px4.get(); }
const dc::NodeStats* WireServer::power_module_stats() const {
  return wires_->power_module ? &wires_->power_module->stats() : nullptr;
}

Result<sockaddr_in> parse_host_port(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0 || colon + 1 == text.size()) {
    return Error{"'" + text + "' is not HOST:PORT"};
  }
  std::string host = text.substr(0, colon);
  if (host == "localhost") host = "127.0.0.1";
  const std::string port_text = text.substr(colon + 1);
  long port = 0;
  for (char c : port_text) {
    if (c < '0' || c > '9' || port > 65535) return Error{"'" + text + "': port '" + port_text + "' is not 1 … 65535"};
    port = port * 10 + (c - '0');
  }
  if (port < 1 || port > 65535) return Error{"'" + text + "': port '" + port_text + "' is not 1 … 65535"};
  auto a = io::ipv4_address(host, static_cast<std::uint16_t>(port));
  if (!a.ok()) return Error{"'" + text + "': host '" + host + "' is not a dotted IPv4 address"};
  return a.value();
}

// ---- set-up --------------------------------------------------------------------------------------------

Result<std::unique_ptr<WireServer>> WireServer::create(const Scenario& scenario, const ServeConfig& config,
                                                       ServeObserver* observer) {
  if (!(config.speed >= 0.05 && config.speed <= 20.0)) return Error{"speed must be in [0.05, 20]"};
  if (config.tick_ns <= 0 || config.max_step_ns < config.tick_ns) return Error{"tick must be > 0 and ≤ max_step"};
  std::unique_ptr<WireServer> s(new WireServer());
  s->config_ = config;
  s->observer_ = observer;
  s->wires_ = std::make_unique<Wires>();
  Wires& w = *s->wires_;
  w.battery_spec = scenario.battery;

  SimulatorOptions options;
  options.lidar = config.ouster.has_value();
  options.imu = true;
  options.camera = false;       // ground-truth coverage is the lockstep mission's business, not the rig's
  options.inspectable = false;  // (and the inspectable set is the expensive part of create())
  options.cache_dir = "";
  auto sim = Simulator::create(scenario, options);
  if (!sim.ok()) return sim.error();
  s->sim_ = std::move(sim).value();
  std::string& d = s->description_;
  char speed[32];
  std::snprintf(speed, sizeof(speed), "%.2f", config.speed);
  d = "scenario " + scenario.name + " (" + scenario.file.string() + "), speed x" + speed + "\n";

  if (config.ouster) {
    const ServeOuster& o = *config.ouster;
    const std::uint16_t lidar_port = ntohs(o.lidar_destination.sin_port);
    if (lidar_port == 0) return Error{"ouster: the lidar destination port must not be 0"};
    auto json = served_metadata_json(scenario.lidar, o.profile, lidar_port, o.imu_port);
    if (!json.ok()) return Error{"ouster: " + json.error().message};
    auto info = ouster::parse_metadata(*json, "served metadata");
    if (!info.ok()) return Error{"ouster: " + info.error().message};
    w.ouster_metadata = std::move(json).value();
    w.ouster_info = std::move(info).value();
    if (w.ouster_info->beams != s->sim_->lidar().rings() ||
        w.ouster_info->columns_per_frame != s->sim_->lidar().columns()) {
      return Error{"ouster: the served metadata does not match the simulated sensor"};
    }
    w.writer = std::make_unique<ouster::PacketWriter>(*w.ouster_info);
    w.packet.assign(w.writer->layout().packet_bytes, 0);
    auto udp = io::UdpSocket::open({"0.0.0.0", 0, 1 << 16, 1, 64});
    if (!udp.ok()) return Error{"ouster: " + udp.error().message};
    w.udp = std::move(udp).value();
    w.lidar_to = o.lidar_destination;
    w.imu_packets = o.imu_port != 0;
    w.imu_to = o.lidar_destination;
    w.imu_to.sin_port = htons(o.imu_port);
    w.body_to_sensor = s->sim_->lidar().body_to_sensor();
    if (!o.metadata_out.empty()) {
      std::ofstream out(o.metadata_out, std::ios::binary | std::ios::trunc);
      out << w.ouster_metadata;
      if (!out) return Error{"ouster: cannot write the metadata to " + o.metadata_out.string()};
    }
    const auto& info_ref = *w.ouster_info;
    d += "  ouster   " + std::string(profile_name(o.profile)) + " " + std::to_string(info_ref.beams) + "x" +
         std::to_string(info_ref.columns_per_frame) + " at " + std::to_string(info_ref.frequency_hz) + " Hz -> " +
         address_text(w.lidar_to) + " (" +
         std::to_string(info_ref.columns_per_frame / info_ref.columns_per_packet * info_ref.frequency_hz) +
         " packets/s of " + std::to_string(w.writer->layout().packet_bytes) + " B)";
    d += w.imu_packets ? ", IMU -> " + address_text(w.imu_to) + " (100 Hz)" : ", no IMU packets";
    if (!o.metadata_out.empty()) d += ", metadata " + o.metadata_out.string();
    d += "\n";
  }

  if (config.vn100) {
    auto pty = io::open_pty();
    if (!pty.ok()) return Error{"vn100: " + pty.error().message};
    w.vn100_device = pty->slave_name;
    w.vn100_slave = std::move(pty->slave);
    auto master = io::SerialPort::adopt(std::move(pty->master), "vn100 pty master", kVn100Baud);
    if (!master.ok()) return Error{"vn100: " + master.error().message};
    w.vn100 = std::make_unique<hil::Vn100Emulator>(std::move(master).value());
    const std::filesystem::path& link = config.vn100->link;
    if (!link.empty()) {
      std::error_code ec;
      const auto st = std::filesystem::symlink_status(link, ec);
      if (std::filesystem::exists(st) && !std::filesystem::is_symlink(st)) {
        return Error{"vn100: " + link.string() + " exists and is not a symbolic link (not replaced)"};
      }
      std::filesystem::remove(link, ec);
      std::filesystem::create_symlink(w.vn100_device, link, ec);
      if (ec) return Error{"vn100: cannot link " + link.string() + " -> " + w.vn100_device + ": " + ec.message()};
      w.vn100_link = link;
    }
    d += "  vn100    " + w.vn100_device + (link.empty() ? "" : " (link " + link.string() + ")") +
         ": binary output once a driver writes register 75, at 800 Hz / divisor up to the scenario's " +
         std::to_string(static_cast<int>(scenario.imu.rate_hz)) + " Hz IMU\n";
  }

  if (config.mavlink) {
    auto link = drivers::autopilot::UdpByteLink::open(config.mavlink->bind_address, config.mavlink->port);
    if (!link.ok()) return link.error();
    w.mavlink_link = std::move(link).value();
    w.px4 = std::make_unique<hil::Px4Emulator>(config.mavlink->px4, *w.mavlink_link);
    d += "  mavlink  udp " + config.mavlink->bind_address + ":" + std::to_string(w.mavlink_link->local_port()) +
         ": PX4-like autopilot, system " + std::to_string(config.mavlink->px4.system_id) +
         "; answers whoever sends to it\n";
  }

  if (config.can) {
    const ServeCan& c = *config.can;
    if (c.kind == ServeCan::Kind::kLocal) {
      auto bus = LocalCanBus::listen(c.target);
      if (!bus.ok()) return bus.error();
      w.can = std::move(bus).value();
      d += "  can      local bus " + c.target;
    } else if (!dc::SocketCanTransport::kernel_supports_can()) {
      s->can_skipped_ = "can " + c.target +
                        ": skipped: this kernel has no CAN support (socket(PF_CAN) fails with EAFNOSUPPORT); "
                        "'modprobe vcan; ip link add dev vcan0 type vcan; ip link set up vcan0' where the kernel "
                        "has it, or --can local:PATH";
      d += "  can      " + c.target + ": skipped, this kernel has no CAN\n";
    } else {
      auto t = dc::SocketCanTransport::open(c.target);
      if (!t.ok()) return t.error();
      w.can = std::make_unique<dc::SocketCanTransport>(std::move(t).value());
      d += "  can      socketcan " + c.target;
    }
    if (w.can) {
      dc::NodeConfig node;
      node.node_id = c.node_id;
      w.power_module = std::make_unique<dc::DroneCanNode>(node, *w.can);
      d += ": power module node " + std::to_string(c.node_id) + ", BatteryInfo at " +
           std::to_string(static_cast<int>(std::lround(1e9 / static_cast<double>(c.battery_period_ns)))) +
           " Hz, NodeStatus at 1 Hz\n";
    }
  }

  WireServer* self = s.get();
  SimulatorSinks sinks;
  if (config.ouster) sinks.lidar = [self](const LidarScan& scan) { self->on_scan(scan); };
  sinks.imu = [self](const ImuSample& sample) { self->on_imu(sample); };
  sinks.battery = [self](const BatteryState& b) { self->on_battery(b); };
  s->sim_->set_sinks(std::move(sinks));
  return s;
}

// ---- what the simulator produces, onto the wires ------------------------------------------------------------

void WireServer::send_lidar_packets(const LidarScan& scan, std::size_t columns_ready) {
  Wires& w = *wires_;
  const std::size_t per_packet = w.ouster_info->columns_per_packet;
  while (w.sent_columns + per_packet <= columns_ready) {
    const std::size_t n =
        w.writer->write_lidar_packet(scan, static_cast<std::uint16_t>(w.sent_columns), std::span(w.packet));
    w.sent_columns += per_packet;
    if (n == 0) continue;  // cannot happen with a scan of the right shape (checked at create)
    if (w.udp->send_to(std::span<const std::uint8_t>(w.packet.data(), n), w.lidar_to)) {
      ++stats_.lidar_packets;
    } else {
      ++stats_.udp_send_failures;
    }
  }
}

void WireServer::on_scan(const LidarScan& scan) {
  send_lidar_packets(scan, scan.columns);
  wires_->sent_columns = 0;
  ++stats_.scans;
  if (observer_ != nullptr) observer_->on_scan_sent(scan);
}

void WireServer::on_imu(const ImuSample& sample) {
  Wires& w = *wires_;
  if (w.udp && w.imu_packets) {
    if (w.next_ouster_imu_ns < 0) {  // on whole 10 ms of simulated time
      w.next_ouster_imu_ns = (sample.stamp_ns + kOusterImuPeriodNs - 1) / kOusterImuPeriodNs * kOusterImuPeriodNs;
    }
    if (sample.stamp_ns >= w.next_ouster_imu_ns) {
      w.next_ouster_imu_ns += kOusterImuPeriodNs;
      const ouster::OusterImuSample o = ouster_imu_sample(sample, w.body_to_sensor);
      const std::size_t n = w.writer->write_imu_packet(o, w.imu_packet);
      if (n > 0 && w.udp->send_to(std::span<const std::uint8_t>(w.imu_packet.data(), n), w.imu_to)) {
        ++stats_.ouster_imu_packets;
      } else {
        ++stats_.udp_send_failures;
      }
    }
  }
  if (w.vn100 && w.vn100->output_enabled()) {
    // A pty nobody reads fills up and would block the writer; a real UART just loses the bytes.
    int queued = 0;
    if (::ioctl(w.vn100_slave.get(), FIONREAD, &queued) == 0 && queued > kVn100BacklogBytes) {
      ::tcflush(w.vn100_slave.get(), TCIFLUSH);
      stats_.vn100_bytes_discarded += static_cast<std::uint64_t>(queued);
    }
    const TimeNs period_ns = static_cast<TimeNs>(w.vn100->output().rate_divisor) * kNsPerS / 800;
    const auto m = vn100_measurement(sample, period_ns, sim_->state().pose.position.z());
    if (w.vn100->step(sample.stamp_ns, m)) ++stats_.vn100_packets;
  }
  if (observer_ != nullptr) observer_->on_imu(sample);
}

void WireServer::on_battery(const BatteryState& battery) {
  Wires& w = *wires_;
  if (w.power_module && battery.stamp_ns >= w.next_battery_info_ns) {
    w.next_battery_info_ns = battery.stamp_ns + config_.can->battery_period_ns;
    if (w.power_module->publish(battery_info(battery, w.battery_spec), w.battery_transfer_id)) {
      ++stats_.battery_infos;
    } else {
      ++stats_.can_back_pressure;
    }
  }
  if (observer_ != nullptr) observer_->on_battery(battery);
}

void WireServer::serve_autopilot() {
  Wires& w = *wires_;
  const VehicleState& v = sim_->state();
  BatteryState b;
  b.stamp_ns = sim_->now_ns();
  b.voltage_v = sim_->battery().voltage_v();
  b.current_a = sim_->battery().current_a();
  b.remaining_fraction = sim_->battery().remaining_fraction();
  w.px4->set_vehicle(px4_vehicle(v, b, w.battery_spec));
  w.px4->step(sim_->now_ns());
  // PX4 tracks offboard setpoints only in OFFBOARD and armed; otherwise it holds where it is (AUTO.LOITER).
  const bool engaged = w.px4->offboard() && w.px4->armed();
  const bool fresh = w.px4->setpoints_received() != w.setpoints_seen;
  w.setpoints_seen = w.px4->setpoints_received();
  if (engaged && (fresh || !w.engaged) && w.px4->last_setpoint()) {
    SetpointRefusal why = SetpointRefusal::kNone;
    const auto sp = setpoint_from_mavlink(*w.px4->last_setpoint(), v.pose.yaw_rad(), why);
    if (sp) {
      sim_->set_setpoint(*sp);
      ++stats_.setpoints_applied;
    } else if (fresh) {
      ++stats_.setpoints_refused;
    }
  } else if (!engaged && w.engaged) {
    Setpoint hold;
    hold.position_enu_m = v.pose.position;
    hold.yaw_rad = v.pose.yaw_rad();
    sim_->set_setpoint(hold);
  }
  w.engaged = engaged;
}

void WireServer::serve_vn100_commands() { wires_->vn100->service_commands(); }

// ---- the real-time loop ----------------------------------------------------------------------------------

void WireServer::print_status(TimeNs wall_ns, bool final_line) {
  if (config_.status_out == nullptr) return;
  const Wires& w = *wires_;
  const VehicleState& v = sim_->state();
  // A fixed buffer and snprintf: printing must not allocate in the loop.
  char line[512];
  int n = std::snprintf(line, sizeof(line), "%s sim %.1f s wall %.1f s | cpu %.0f%% late %llu slip %.2f s",
                        final_line ? "served:" : "t", ns_to_seconds(stats_.sim_ns), ns_to_seconds(wall_ns),
                        wall_ns > 0 ? 100.0 * static_cast<double>(stats_.work_ns) / static_cast<double>(wall_ns) : 0.0,
                        static_cast<unsigned long long>(stats_.late_ticks), ns_to_seconds(stats_.slipped_ns));
  auto append = [&](const char* fmt, auto... args) {
    if (n >= 0 && static_cast<std::size_t>(n) < sizeof(line)) {
      n += std::snprintf(line + n, sizeof(line) - static_cast<std::size_t>(n), fmt, args...);
    }
  };
  if (w.writer) {
    append(" | ouster %llu pkt %llu scans %llu imu", static_cast<unsigned long long>(stats_.lidar_packets),
           static_cast<unsigned long long>(stats_.scans), static_cast<unsigned long long>(stats_.ouster_imu_packets));
  }
  if (w.vn100) {
    append(" | vn100 %s %llu pkt", w.vn100->output_enabled() ? "on" : "idle",
           static_cast<unsigned long long>(stats_.vn100_packets));
  }
  if (w.px4) {
    append(" | px4 %s%s sp %llu", w.px4->offboard() ? "OFFBOARD" : "HOLD", w.px4->armed() ? " armed" : "",
           static_cast<unsigned long long>(w.px4->setpoints_received()));
  }
  if (w.power_module) {
    append(" | can %llu batt", static_cast<unsigned long long>(stats_.battery_infos));
  }
  append(" | pos %.2f %.2f %.2f m | batt %.2f V %.0f%%", v.pose.position.x(), v.pose.position.y(), v.pose.position.z(),
         sim_->battery().voltage_v(), 100.0 * sim_->battery().remaining_fraction());
  std::fputs(line, config_.status_out);
  std::fputc('\n', config_.status_out);
  std::fflush(config_.status_out);
}

void WireServer::run(const std::atomic<bool>& stop) {
  if (ran_) return;
  ran_ = true;
  const TimeNs wall0 = io::monotonic_now_ns();
  const TimeNs sim0 = sim_->now_ns();
  const TimeNs end_ns = config_.duration_ns > 0 ? sim0 + config_.duration_ns : 0;
  TimeNs base_wall = wall0;  // moves forward when time slips
  TimeNs base_sim = sim0;
  TimeNs next_tick = wall0;
  TimeNs next_status = wall0 + config_.status_period_ns;
  Wires& w = *wires_;
  for (;;) {
    if (stop.load(std::memory_order_relaxed)) break;
    const TimeNs wall = io::monotonic_now_ns();
    TimeNs target = base_sim + static_cast<TimeNs>(std::llround(static_cast<double>(wall - base_wall) * config_.speed));
    if (target - sim_->now_ns() > config_.max_step_ns) {
      // The simulator fell behind: serve at most max_step now and give the rest up (reported), rather
      // than spiral into ever longer steps.
      const TimeNs keep = sim_->now_ns() + config_.max_step_ns;
      stats_.slipped_ns += target - keep;
      base_sim = keep;
      base_wall = wall;
      target = keep;
    }
    const bool last = end_ns > 0 && target >= end_ns;
    if (last) target = end_ns;

    if (w.px4) serve_autopilot();
    if (w.vn100) serve_vn100_commands();
    sim_->step_to(target);
    if (w.writer) send_lidar_packets(sim_->lidar_scan_in_progress(), sim_->lidar_columns_taken());
    if (w.power_module) w.power_module->step(sim_->now_ns(), 0);
    if (observer_ != nullptr) observer_->on_tick(sim_->now_ns(), sim_->state());

    const TimeNs done = io::monotonic_now_ns();
    ++stats_.ticks;
    stats_.work_ns += done - wall;
    stats_.max_work_ns = std::max(stats_.max_work_ns, done - wall);
    stats_.sim_ns = sim_->now_ns() - sim0;
    if (config_.status_period_ns > 0 && done >= next_status) {
      print_status(done - wall0, false);
      next_status += config_.status_period_ns;
      if (next_status <= done) next_status = done + config_.status_period_ns;
    }
    if (last) break;
    next_tick += config_.tick_ns;
    if (next_tick <= done) {
      ++stats_.late_ticks;  // do not burst to catch up: the next tick starts now
      next_tick = done;
    }
    const timespec ts{static_cast<time_t>(next_tick / kNsPerS), static_cast<long>(next_tick % kNsPerS)};
    while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
      if (stop.load(std::memory_order_relaxed)) break;  // a signal: look at the stop flag now
    }
  }
  stats_.wall_ns = io::monotonic_now_ns() - wall0;
  stats_.sim_ns = sim_->now_ns() - sim0;
  if (config_.status_period_ns > 0) print_status(stats_.wall_ns, true);
}

}  // namespace ballast::sim
