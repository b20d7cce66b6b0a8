#include "drivers/vn100/vn100_driver.hpp"

#include "drivers/io/clock.hpp"

namespace ballast::drivers::vn100 {

Result<std::unique_ptr<Vn100Driver>> Vn100Driver::open(const std::string& device, std::uint32_t baud,
                                                       ImuSampleSink& sink) {
  auto port = io::SerialPort::open(device, baud);
  if (!port) return Error{"vn100: " + port.error().message};
  return over(std::move(port.value()), sink);
}

std::unique_ptr<Vn100Driver> Vn100Driver::over(io::SerialPort port, ImuSampleSink& sink) {
  return std::unique_ptr<Vn100Driver>(new Vn100Driver(std::move(port), sink));
}

void Vn100Driver::on_measurement(const Vn100Measurement& m, TimeNs receive_ns) {
  ImuSample sample;
  if (!to_imu_sample(m, receive_ns, sample)) {
    ++stats_.packets_without_imu;
    return;
  }
  ++stats_.samples;
  ++pushed_this_poll_;
  sink_->push_imu(sample);
}

void Vn100Driver::on_ascii(std::string_view body, TimeNs /*receive_ns*/) {
  const AsciiResponse r = parse_response(body);
  if (r.kind == AsciiResponse::Kind::kError) {
    ++stats_.sensor_errors;
    stats_.last_sensor_error = r.error_code;
  }
  if (!awaiting_) return;
  const bool echo = r.kind == AsciiResponse::Kind::kBinaryOutputWrite &&
                    r.output.output_index == expected_.output_index && r.output.async_mode == expected_.async_mode &&
                    r.output.rate_divisor == expected_.rate_divisor &&
                    r.output.common_fields == expected_.common_fields;
  if (echo || r.kind == AsciiResponse::Kind::kError) {
    answered_ = true;
    answer_ = r;
  }
}

Status Vn100Driver::configure(const BinaryOutputConfig& config, TimeNs timeout_ns, int attempts) {
  if (Status s = check_output_config(config, port_.baud()); !s) return s;
  std::array<char, 96> command{};
  const std::size_t n = format_write_binary_output(config, command);
  const std::string reg = "register " + std::to_string(config.register_id());
  for (int attempt = 0; attempt < attempts; ++attempt) {
    expected_ = config;
    awaiting_ = true;
    answered_ = false;
    if (Status s = port_.write_all(std::span(reinterpret_cast<const std::uint8_t*>(command.data()), n), timeout_ns);
        !s) {
      awaiting_ = false;
      return Error{"vn100: writing " + reg + ": " + s.error().message};
    }
    const TimeNs deadline = io::monotonic_now_ns() + timeout_ns;
    while (!answered_ && io::monotonic_now_ns() < deadline) (void)poll(5 * kNsPerMs);
    awaiting_ = false;
    if (!answered_) continue;
    if (answer_.kind == AsciiResponse::Kind::kError) {
      return Error{"vn100: " + reg + " write refused: VNERR " + std::to_string(answer_.error_code) + " (" +
                   error_text(answer_.error_code) + ")"};
    }
    return {};
  }
  return Error{"vn100: no answer to the " + reg + " write after " + std::to_string(attempts) + " attempts of " +
               std::to_string(timeout_ns / kNsPerMs) + " ms on " + port_.name()};
}

std::size_t Vn100Driver::poll(TimeNs timeout_ns) {
  pushed_this_poll_ = 0;
  TimeNs wait_ns = timeout_ns;
  for (int round = 0; round < 16; ++round) {  // bounded: at most 16 KiB per step
    const long n = port_.read_some(read_buf_, wait_ns);
    if (n < 0) {
      ++stats_.read_errors;
      break;
    }
    if (n == 0) break;
    stats_.bytes += static_cast<std::uint64_t>(n);
    // The host receive time of these bytes: the driver's sample stamp (the sensor's own clock is in
    // sensor_time_ns when TimeStartup is configured).
    parser_.feed(std::span<const std::uint8_t>(read_buf_.data(), static_cast<std::size_t>(n)), io::monotonic_now_ns());
    wait_ns = 0;
  }
  return pushed_this_poll_;
}

}  // namespace ballast::drivers::vn100
