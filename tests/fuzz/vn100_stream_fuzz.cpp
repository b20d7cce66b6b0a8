// Fuzz target: the VN-100 serial stream parser (binary packets, ASCII lines, garbage), with every
// delivered measurement converted to an ImuSample and every ASCII line parsed as a response.
#include "drivers/vn100/vn100_protocol.hpp"
#include "fuzz_target.hpp"

using namespace ballast;
using namespace ballast::drivers::vn100;

namespace {
class Handler : public Vn100Handler {
 public:
  void on_measurement(const Vn100Measurement& m, TimeNs t) override {
    ImuSample s;
    (void)to_imu_sample(m, t, s);
  }
  void on_ascii(std::string_view body, TimeNs) override {
    const AsciiResponse r = parse_response(body);
    (void)error_text(r.error_code);
  }
};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Handler h;
  Vn100Parser parser(h);
  // Feed in uneven chunks, as read() would return them.
  std::size_t offset = 0;
  std::size_t chunk = 1;
  while (offset < size) {
    const std::size_t n = size - offset < chunk ? size - offset : chunk;
    parser.feed(std::span(data + offset, n), static_cast<TimeNs>(offset));
    offset += n;
    chunk = chunk * 3 % 61 + 1;
  }
  return 0;
}

std::vector<std::vector<std::uint8_t>> ballast::fuzz::seeds() {
  std::vector<std::vector<std::uint8_t>> out;
  Vn100Measurement m;
  m.time_startup_ns = 123456789;
  m.quaternion_xyzw = {0, 0, 0.7071F, 0.7071F};
  m.angular_rate_frd_radps = {0.01F, 0.02F, 0.03F};
  m.accel_frd_mps2 = {0.1F, 0.2F, -9.81F};
  for (std::uint16_t mask : {std::uint16_t{kTimeStartup | kQuaternion | kAngularRate | kAccel}, std::uint16_t{0x7FFF},
                             std::uint16_t{kYawPitchRoll | kImu | kMagPres | kDeltaTheta}}) {
    std::vector<std::uint8_t> p(Vn100Parser::kMaxPacket);
    p.resize(write_common_packet(m, mask, p));
    std::vector<std::uint8_t> seed = p;
    seed.insert(seed.end(), p.begin(), p.end());
    out.push_back(seed);
  }
  std::array<char, 64> line{};
  BinaryOutputConfig c;
  const std::size_t n = format_write_binary_output(c, line);
  out.emplace_back(line.begin(), line.begin() + static_cast<long>(n));
  const std::string err = "$VNERR,12*72\r\n";
  out.emplace_back(err.begin(), err.end());
  return out;
}
