// ballast-bench rt: the executive's numbers (DESIGN §7), one JSON object per line on stdout.
//   spsc      SpscRing vs a std::mutex-guarded std::deque, two threads, 8-byte messages, same run
//   jitter    start jitter of a 100 Hz rate group, idle and with a CPU hog on the other core
//   lockstep  base ticks per second of a lockstep executive, as a multiple of real time
// Options: --only spsc|jitter|lockstep   --seconds S (jitter run length, default 10)
//          --load none|cpu|both (default both)   --messages N (spsc, default 20000000)
//          --raw-baseline (jitter: also measure a bare clock_nanosleep loop, the named baseline)
//          --cpu N --hog-cpu N (jitter: where the 100 Hz group and the hog run; default from the core map)
#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <deque>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <pthread.h>
#include <sched.h>
#include <sys/utsname.h>
#include <unistd.h>

#include "bench/bench_registry.hpp"
#include "rt/core_class.hpp"
#include "rt/executive.hpp"
#include "rt/realtime.hpp"
#include "rt/spsc_ring.hpp"

namespace ballast::bench {
namespace {

using rt::kNsPerMs;
using rt::kNsPerS;
using rt::kNsPerUs;
using rt::TimeNs;

constexpr std::size_t kQueueCapacity = 1024;
constexpr int kSpscFifoPriority = 10;  // low: above every normal process, below the executive's groups

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield" ::: "memory");
#endif
}

/// The same waiting strategy for both queues: spin briefly, then give the CPU away (the machine may
/// have fewer free cores than threads).
struct Backoff {
  int spins = 0;
  void wait() {
    if (++spins < 64) {
      cpu_relax();
    } else {
      spins = 0;
      sched_yield();
    }
  }
};

/// The baseline: the queue most code would write first, bounded like the ring so both have the same
/// back-pressure.
class MutexQueue {
 public:
  bool try_push(std::uint64_t v) {
    std::lock_guard lock(mutex_);
    if (queue_.size() == kQueueCapacity) return false;
    queue_.push_back(v);
    return true;
  }
  bool try_pop(std::uint64_t& out) {
    std::lock_guard lock(mutex_);
    if (queue_.empty()) return false;
    out = queue_.front();
    queue_.pop_front();
    return true;
  }

 private:
  std::mutex mutex_;
  std::deque<std::uint64_t> queue_;
};

struct Transfer {
  double msgs_per_s = 0.0;
  bool checksum_ok = false;
};

/// How the two threads run: SCHED_FIFO and pinned to separate CPUs (how the flight program's rate-group
/// threads use a ring), or as the scheduler likes (SCHED_OTHER, unpinned; shares the CPUs with whatever
/// else runs).
struct ThreadPlacement {
  bool fifo = false;
  int producer_cpu = -1;
  int consumer_cpu = -1;
};

void place_self(const ThreadPlacement& placement, bool producer) {
  if (!placement.fifo) return;
  const int cpu = producer ? placement.producer_cpu : placement.consumer_cpu;
  (void)rt::pin_current_thread(std::vector<int>{cpu});
  (void)rt::set_fifo_priority(kSpscFifoPriority);
}

void unplace_self() {
  sched_param param{};
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &param);
  cpu_set_t all;
  CPU_ZERO(&all);
  for (unsigned cpu = 0; cpu < std::thread::hardware_concurrency(); ++cpu) CPU_SET(cpu, &all);
  pthread_setaffinity_np(pthread_self(), sizeof(all), &all);
}

/// Producer thread pushes 0..messages-1; this thread pops and sums. Timed from the start signal to the
/// last pop.
template <class Queue>
Transfer transfer(Queue& queue, std::uint64_t messages, const ThreadPlacement& placement) {
  std::atomic<bool> go{false};
  std::thread producer([&] {
    place_self(placement, true);
    while (!go.load(std::memory_order_acquire)) cpu_relax();
    Backoff backoff;
    for (std::uint64_t i = 0; i < messages; ++i) {
      while (!queue.try_push(i)) backoff.wait();
    }
  });
  place_self(placement, false);
  std::uint64_t sum = 0;
  std::uint64_t received = 0;
  Backoff backoff;
  const TimeNs start_ns = rt::monotonic_now_ns();
  go.store(true, std::memory_order_release);
  while (received < messages) {
    std::uint64_t v = 0;
    if (queue.try_pop(v)) {
      sum += v;
      ++received;
    } else {
      backoff.wait();
    }
  }
  const TimeNs elapsed_ns = rt::monotonic_now_ns() - start_ns;
  producer.join();
  unplace_self();
  return Transfer{static_cast<double>(messages) * 1e9 / static_cast<double>(elapsed_ns),
                  sum == messages * (messages - 1) / 2};
}

/// Whether this process may use SCHED_FIFO (tried on a short-lived thread, so nothing else changes).
bool fifo_permitted() {
  bool ok = false;
  std::thread probe([&] { ok = rt::set_fifo_priority(kSpscFifoPriority).ok(); });
  probe.join();
  return ok;
}

double loadavg_1m() {
  double load[1] = {0.0};
  return getloadavg(load, 1) == 1 ? load[0] : -1.0;
}

std::string kernel_release() {
  utsname u{};
  return uname(&u) == 0 ? std::string(u.release) : std::string("unknown");
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

void bench_spsc(std::uint64_t messages, const ThreadPlacement& placement) {
  constexpr int kTrials = 5;
  const std::uint64_t baseline_messages = messages / 10;  // ~10x slower; rates are compared, not times
  std::vector<double> ring_rates;
  std::vector<double> mutex_rates;
  bool ok = true;
  for (int trial = 0; trial < kTrials; ++trial) {  // interleaved, so drifting machine load hits both
    auto ring = std::make_unique<rt::SpscRing<std::uint64_t, kQueueCapacity>>();
    const Transfer r = transfer(*ring, messages, placement);
    MutexQueue mutex_queue;
    const Transfer m = transfer(mutex_queue, baseline_messages, placement);
    ring_rates.push_back(r.msgs_per_s);
    mutex_rates.push_back(m.msgs_per_s);
    ok = ok && r.checksum_ok && m.checksum_ok;
    std::cerr << "spsc (" << (placement.fifo ? "fifo, pinned" : "other, unpinned") << ") trial " << trial << ": ring "
              << r.msgs_per_s / 1e6 << " M/s, mutex queue " << m.msgs_per_s / 1e6 << " M/s\n";
  }
  const double ring = median(ring_rates);
  const double baseline = median(mutex_rates);
  const double load = loadavg_1m();
  std::printf(
      "{\"bench\":\"spsc\",\"msgs_per_s\":%.0f,\"baseline\":\"mutex_queue\",\"baseline_msgs_per_s\":%.0f,"
      "\"speedup\":%.2f,\"message_bytes\":8,\"capacity\":%zu,\"messages\":%llu,\"baseline_messages\":%llu,"
      "\"trials\":%d,\"statistic\":\"median\",\"sched\":\"%s\",\"producer_cpu\":%d,\"consumer_cpu\":%d,"
      "\"checksum_ok\":%s,\"cpus\":%u,\"loadavg_1m\":%.2f}\n",
      ring, baseline, ring / baseline, kQueueCapacity, static_cast<unsigned long long>(messages),
      static_cast<unsigned long long>(baseline_messages), kTrials, placement.fifo ? "fifo" : "other",
      placement.producer_cpu, placement.consumer_cpu, ok ? "true" : "false", std::thread::hardware_concurrency(), load);
  std::fflush(stdout);
}

/// Records each run's start latency against its release time into a pre-sized buffer.
struct JitterProbe {
  std::vector<TimeNs> latency_ns;
  std::size_t count = 0;
  void run(TimeNs release_ns) {
    const TimeNs latency = rt::monotonic_now_ns() - release_ns;
    if (count < latency_ns.size()) latency_ns[count++] = latency;
  }
};

void pin_self(int cpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
}

/// Where the 100 Hz group and the hog run. Default: the last big core of the detected core map (an A73
/// on the A311D2) and, for the hog, another core of the same class (sharing its L2, the worst realistic
/// neighbour), else CPU 0. Without core-type information (x86): the last CPU, and CPU 0 for the hog.
struct JitterCpus {
  int rt_cpu = -1;
  int hog_cpu = -1;
  std::string source;
};

JitterCpus choose_jitter_cpus(int rt_override, int hog_override) {
  const int cpus = static_cast<int>(std::thread::hardware_concurrency());
  JitterCpus out{cpus - 1, cpus > 1 ? 0 : cpus - 1, "last CPU, hog on CPU 0"};
  auto map = rt::detect_core_map(rt::CoreClassConfig{});
  if (map.ok() && !map->big.empty()) {
    out.rt_cpu = map->big.back();
    out.hog_cpu = map->big.size() > 1 ? map->big.front() : (map->little.empty() ? 0 : map->little.front());
    out.source = map->describe();
  }
  if (rt_override >= 0) out.rt_cpu = rt_override;
  if (hog_override >= 0) out.hog_cpu = hog_override;
  if (rt_override >= 0 || hog_override >= 0) out.source = "command line";
  return out;
}

JitterCpus g_jitter_cpus;

void bench_jitter(const std::string& load, double seconds) {
  const int rt_cpu = g_jitter_cpus.rt_cpu;  // the 100 Hz group
  const int hog_cpu = g_jitter_cpus.hog_cpu;
  JitterProbe probe;
  const auto expected = static_cast<std::size_t>(seconds * 100.0);
  probe.latency_ns.assign(expected + 16, 0);
  const rt::TaskSpec table[] = {{"control", probe, rt::Rate::hz(100), rt::CoreClass::big, 80, 1000}};
  rt::ExecutiveConfig config;
  config.base_period_ns = 10 * kNsPerMs;
  config.realtime_mode = rt::RealtimeMode::flight;
  config.lock_memory = true;
  auto cores = rt::build_core_map({}, rt::CoreClassConfig{std::to_string(rt_cpu), ""}, {}, "");
  config.cores = cores.value();

  std::atomic<bool> hog_stop{false};
  std::thread hog;
  if (load == "cpu") {
    hog = std::thread([&] {
      pin_self(hog_cpu);
      volatile std::uint64_t x = 1;
      while (!hog_stop.load(std::memory_order_relaxed)) x = x * 6364136223846793005ULL + 1;
    });
  }
  auto exec = rt::Executive::create(config, table).value();
  std::string sched = "fifo";
  if (auto status = exec->start(); !status) {
    std::cerr << "jitter: " << status.error().message << "\njitter: falling back to development mode\n";
    config.realtime_mode = rt::RealtimeMode::development;
    config.notice = nullptr;
    exec = rt::Executive::create(config, table).value();
    if (!exec->start().ok()) return;
    sched = "other";
  }
  if (!exec->realtime_granted()) sched = "other";
  const double load_before = loadavg_1m();
  std::this_thread::sleep_for(std::chrono::nanoseconds(static_cast<TimeNs>(seconds * 1e9) + 5 * kNsPerMs));
  exec->stop();
  hog_stop.store(true);
  if (hog.joinable()) hog.join();

  std::vector<TimeNs> samples(probe.latency_ns.begin(),
                              probe.latency_ns.begin() + static_cast<std::ptrdiff_t>(probe.count));
  std::sort(samples.begin(), samples.end());
  const auto quantile_us = [&](double q) {
    if (samples.empty()) return 0.0;
    const auto i = std::min(samples.size() - 1, static_cast<std::size_t>(q * static_cast<double>(samples.size())));
    return static_cast<double>(samples[i]) / 1e3;
  };
  const rt::TaskStatsSnapshot stats = exec->task_stats(0);
  std::printf(
      "{\"bench\":\"jitter\",\"rate_hz\":100,\"samples\":%zu,\"p50_us\":%.1f,\"p99_us\":%.1f,\"max_us\":%.1f,"
      "\"load\":\"%s\",\"sched\":\"%s\",\"priority\":80,\"cpu\":%d,\"hog_cpu\":%d,\"mlock\":%s,\"seconds\":%.1f,"
      "\"slips\":%llu,\"overruns\":%llu,\"stats_jitter_max_us\":%.1f,\"stats_p99_bucket_us\":%lld,"
      "\"loadavg_1m\":%.2f,\"kernel\":\"%s\",\"cpu_choice\":\"%s\"}\n",
      samples.size(), quantile_us(0.50), quantile_us(0.99),
      samples.empty() ? 0.0 : static_cast<double>(samples.back()) / 1e3, load.c_str(), sched.c_str(), rt_cpu,
      load == "cpu" ? hog_cpu : -1, exec->realtime_granted() ? "true" : "false", seconds,
      static_cast<unsigned long long>(stats.slips), static_cast<unsigned long long>(stats.overruns),
      static_cast<double>(stats.jitter_max_ns) / 1e3, static_cast<long long>(stats.jitter_quantile_upper_us(0.99)),
      load_before, kernel_release().c_str(), g_jitter_cpus.source.c_str());
  std::fflush(stdout);
}

/// The named baseline for jitter: the bare loop every real-time tutorial shows (cyclictest's core), on
/// the same CPU at the same priority with memory locked, no executive around it. What the executive
/// adds is the difference between the two lines.
void bench_jitter_raw_loop(const std::string& load, double seconds) {
  const int rt_cpu = g_jitter_cpus.rt_cpu;
  const int hog_cpu = g_jitter_cpus.hog_cpu;
  const auto count = static_cast<std::size_t>(seconds * 100.0);
  std::vector<TimeNs> samples(count, 0);
  std::atomic<bool> hog_stop{false};
  std::thread hog;
  if (load == "cpu") {
    hog = std::thread([&] {
      pin_self(hog_cpu);
      volatile std::uint64_t x = 1;
      while (!hog_stop.load(std::memory_order_relaxed)) x = x * 6364136223846793005ULL + 1;
    });
  }
  const bool locked = rt::lock_memory().ok();
  bool fifo = false;
  std::thread loop([&] {
    (void)rt::pin_current_thread(std::vector<int>{rt_cpu});
    fifo = rt::set_fifo_priority(80).ok();
    TimeNs next_ns = rt::monotonic_now_ns() + 10 * kNsPerMs;
    for (std::size_t i = 0; i < count; ++i) {
      const timespec wake = rt::to_timespec(next_ns);
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &wake, nullptr) == EINTR) {
      }
      samples[i] = rt::monotonic_now_ns() - next_ns;
      next_ns += 10 * kNsPerMs;
    }
  });
  const double load_before = loadavg_1m();
  loop.join();
  hog_stop.store(true);
  if (hog.joinable()) hog.join();
  std::sort(samples.begin(), samples.end());
  const auto quantile_us = [&](double q) {
    const auto i = std::min(samples.size() - 1, static_cast<std::size_t>(q * static_cast<double>(samples.size())));
    return static_cast<double>(samples[i]) / 1e3;
  };
  std::printf(
      "{\"bench\":\"jitter_baseline\",\"impl\":\"raw_clock_nanosleep_loop\",\"rate_hz\":100,\"samples\":%zu,"
      "\"p50_us\":%.1f,\"p99_us\":%.1f,\"max_us\":%.1f,\"load\":\"%s\",\"sched\":\"%s\",\"priority\":80,\"cpu\":%d,"
      "\"mlock\":%s,\"seconds\":%.1f,\"loadavg_1m\":%.2f}\n",
      samples.size(), quantile_us(0.50), quantile_us(0.99), static_cast<double>(samples.back()) / 1e3, load.c_str(),
      fifo ? "fifo" : "other", rt_cpu, locked ? "true" : "false", seconds, load_before);
  std::fflush(stdout);
}

/// A flight-shaped table of trivial tasks under the lockstep executive: how much faster than real time
/// the executive itself can go (the tasks' own work comes on top).
void bench_lockstep() {
  struct Work {
    std::uint64_t state = 1;
    void run(TimeNs now) { state = state * 6364136223846793005ULL + static_cast<std::uint64_t>(now); }
  } imu, control, mapping, planning, telemetry;
  const rt::TaskSpec table[] = {
      {"imu", imu, rt::Rate::hz(400), rt::CoreClass::little, 90, 200},
      {"control", control, rt::Rate::hz(100), rt::CoreClass::big, 80, 2000},
      {"mapping", mapping, rt::Rate::hz(20), rt::CoreClass::big, 60, 40000},
      {"planning", planning, rt::Rate::hz(2), rt::CoreClass::big, 40, 400000, 3},
      {"telemetry", telemetry, rt::Rate::hz(10), rt::CoreClass::little, 30, 2000},
  };
  rt::VirtualClock clock;
  rt::ExecutiveConfig config;
  config.base_period_ns = 2'500'000;
  config.clock_mode = rt::ClockMode::lockstep;
  config.virtual_clock = &clock;
  auto exec = rt::Executive::create(config, table).value();
  if (!exec->start().ok()) return;
  constexpr TimeNs kVirtualNs = 600 * kNsPerS;  // ten simulated minutes
  const TimeNs start_ns = rt::monotonic_now_ns();
  const std::uint64_t ticks = exec->advance_to(kVirtualNs);
  const TimeNs host_ns = rt::monotonic_now_ns() - start_ns;
  std::printf(
      "{\"bench\":\"lockstep\",\"ticks_per_s\":%.0f,\"baseline\":\"real_time\",\"baseline_ticks_per_s\":400,"
      "\"speedup\":%.0f,\"virtual_s\":600,\"host_s\":%.4f,\"tasks\":5,\"task_runs_per_tick\":%.3f}\n",
      static_cast<double>(ticks) * 1e9 / static_cast<double>(host_ns),
      static_cast<double>(kVirtualNs) / static_cast<double>(host_ns), static_cast<double>(host_ns) / 1e9,
      static_cast<double>(exec->task_stats(0).runs + exec->task_stats(1).runs + exec->task_stats(2).runs +
                          exec->task_stats(3).runs + exec->task_stats(4).runs) /
          static_cast<double>(ticks));
  std::fflush(stdout);
}

int run_rt_bench(const std::vector<std::string>& args) {
  std::string only;
  std::string load = "both";
  double seconds = 10.0;
  std::uint64_t messages = 20'000'000;
  bool raw_baseline = false;
  int rt_cpu = -1;
  int hog_cpu = -1;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    const bool has_value = i + 1 < args.size();
    if (a == "--help") {
      std::cout << "ballast-bench rt [--only spsc|jitter|lockstep] [--seconds S] [--load none|cpu|both] [--messages N] "
                   "[--raw-baseline]\n"
                   "                [--cpu N] [--hog-cpu N]\n";
      return 0;
    } else if (a == "--cpu" && has_value) {
      rt_cpu = std::atoi(args[++i].c_str());
    } else if (a == "--hog-cpu" && has_value) {
      hog_cpu = std::atoi(args[++i].c_str());
    } else if (a == "--raw-baseline") {
      raw_baseline = true;
    } else if (a == "--only" && has_value) {
      only = args[++i];
    } else if (a == "--load" && has_value) {
      load = args[++i];
    } else if (a == "--seconds" && has_value) {
      seconds = std::atof(args[++i].c_str());
    } else if (a == "--messages" && has_value) {
      messages = std::strtoull(args[++i].c_str(), nullptr, 10);
    } else {
      std::cerr << "ballast-bench rt: unknown or incomplete option '" << a << "' (try --help)\n";
      return 2;
    }
  }
  if ((!only.empty() && only != "spsc" && only != "jitter" && only != "lockstep") ||
      (load != "none" && load != "cpu" && load != "both") || !(seconds > 0.0) || messages < 1000) {
    std::cerr << "ballast-bench rt: bad option value (try --help)\n";
    return 2;
  }
  if (only.empty() || only == "spsc") {
    const unsigned cpus = std::thread::hardware_concurrency();
    if (cpus >= 2 && fifo_permitted()) {
      bench_spsc(messages, ThreadPlacement{true, 0, 1});
    } else {
      std::cerr << "spsc: no SCHED_FIFO permission or one CPU: measuring unpinned SCHED_OTHER only\n";
    }
    bench_spsc(messages, ThreadPlacement{});
  }
  if (only.empty() || only == "lockstep") bench_lockstep();
  if (only.empty() || only == "jitter") {
    g_jitter_cpus = choose_jitter_cpus(rt_cpu, hog_cpu);
    for (const char* which : {"none", "cpu"}) {
      if (load != which && load != "both") continue;
      bench_jitter(which, seconds);
      if (raw_baseline) bench_jitter_raw_loop(which, seconds);
    }
  }
  return 0;
}

}  // namespace

BALLAST_BENCH_SUITE(rt, "SPSC ring vs mutex queue, 100 Hz start jitter idle/loaded, lockstep speed", run_rt_bench);

}  // namespace ballast::bench
