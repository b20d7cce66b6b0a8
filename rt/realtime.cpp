#include "rt/realtime.hpp"

#include <cerrno>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>

#include <alloca.h>
#include <linux/capability.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

namespace ballast::rt {
namespace {

std::string errno_text(int error) {
  const char* name = strerrorname_np(error);  // "EPERM"; glibc >= 2.32
  return (name != nullptr ? std::string(name) : "errno " + std::to_string(error)) + ": " + std::strerror(error);
}

std::string limit_text(rlim_t value, bool bytes) {
  if (value == RLIM_INFINITY) return "unlimited";
  if (bytes) return std::to_string(value / 1024) + " KiB";
  return std::to_string(value);
}

/// The program as a person would type it after setcap.
std::string program_path() {
  char buffer[PATH_MAX] = {};
  const ssize_t n = readlink("/proc/self/exe", buffer, sizeof(buffer) - 1);
  return n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : std::string("<program>");
}

}  // namespace

void write_notice_to_stderr(std::string_view line) noexcept {
  std::string text(line);
  text += '\n';
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = write(STDERR_FILENO, text.data() + done, text.size() - done);
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

bool has_effective_capability(int capability) noexcept {
  __user_cap_header_struct header{};
  header.version = _LINUX_CAPABILITY_VERSION_3;
  header.pid = 0;
  __user_cap_data_struct data[_LINUX_CAPABILITY_U32S_3] = {};
  if (syscall(SYS_capget, &header, data) != 0) return false;
  const auto word = static_cast<std::size_t>(capability) / 32U;
  const auto bit = static_cast<unsigned>(capability) % 32U;
  return word < _LINUX_CAPABILITY_U32S_3 && ((data[word].effective >> bit) & 1U) != 0;
}

/// The process's mapped size in bytes (the kernel's mm->total_vm), from /proc/self/statm; 0 if unknown.
std::size_t mapped_bytes() {
  std::FILE* statm = std::fopen("/proc/self/statm", "r");
  if (statm == nullptr) return 0;
  unsigned long pages = 0;
  const bool ok = std::fscanf(statm, "%lu", &pages) == 1;
  std::fclose(statm);
  return ok ? pages * static_cast<std::size_t>(sysconf(_SC_PAGESIZE)) : 0;
}

Status lock_memory() {
  rlimit limit{};
  getrlimit(RLIMIT_MEMLOCK, &limit);
  const bool capable = has_effective_capability(CAP_IPC_LOCK);
  int error = 0;
  // The kernel's admission test for MCL_CURRENT (mm/mlock.c, SYSCALL mlockall): refused with ENOMEM
  // unless total_vm <= RLIMIT_MEMLOCK or the caller has CAP_IPC_LOCK. Made explicit because sanitizer
  // runtimes replace mlockall() with a no-op that always succeeds, and a flight-mode check must not lie
  // in a sanitizer build.
  if (!capable && limit.rlim_cur != RLIM_INFINITY && mapped_bytes() > limit.rlim_cur) {
    error = ENOMEM;
  } else if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    return {};
  } else {
    error = errno;
  }
  return Error{"memory locking: mlockall(MCL_CURRENT|MCL_FUTURE) failed (" + errno_text(error) +
               "): RLIMIT_MEMLOCK is " + limit_text(limit.rlim_cur, true) +
               (capable ? "" : " and the process lacks CAP_IPC_LOCK") +
               ". Grant it with `ulimit -l unlimited` in the launching shell (or `<user> - memlock unlimited` in "
               "/etc/security/limits.conf), `setcap cap_ipc_lock+ep " +
               program_path() + "`, or `LimitMEMLOCK=infinity` in the systemd unit"};
}

Status set_fifo_priority(int priority) {
  if (priority < 1 || priority > 99) {
    return Error{"SCHED_FIFO priority " + std::to_string(priority) + " is outside 1..99"};
  }
  sched_param param{};
  param.sched_priority = priority;
  const int error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
  if (error == 0) return {};
  rlimit limit{};
  getrlimit(RLIMIT_RTPRIO, &limit);
  const bool capable = has_effective_capability(CAP_SYS_NICE);
  const std::string p = std::to_string(priority);
  return Error{"real-time scheduling: SCHED_FIFO priority " + p + " refused (" + errno_text(error) +
               "): RLIMIT_RTPRIO is " + limit_text(limit.rlim_cur, false) + " (needs >= " + p + ")" +
               (capable ? "" : " and the process lacks CAP_SYS_NICE") + ". Grant it with `ulimit -r " + p +
               "` in the launching shell (or `<user> - rtprio " + p +
               "` in /etc/security/limits.conf), `setcap cap_sys_nice+ep " + program_path() +
               "`, or `LimitRTPRIO=" + p + "` (or `AmbientCapabilities=CAP_SYS_NICE`) in the systemd unit"};
}

Status pin_current_thread(std::span<const int> cpus) {
  if (cpus.empty()) return {};
  cpu_set_t set;
  CPU_ZERO(&set);
  std::string list;
  for (int cpu : cpus) {
    if (cpu < 0 || cpu >= CPU_SETSIZE) return Error{"CPU affinity: CPU " + std::to_string(cpu) + " is out of range"};
    CPU_SET(static_cast<std::size_t>(cpu), &set);
    list += (list.empty() ? "" : ",") + std::to_string(cpu);
  }
  const int error = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
  if (error == 0) return {};
  return Error{"CPU affinity: pinning to CPUs " + list + " failed (" + errno_text(error) +
               "): the CPUs are offline or outside this process's cpuset (check `taskset -p $$`, the cgroup's "
               "cpuset.cpus, and the core-class configuration)"};
}

std::size_t prefault_stack(std::size_t bytes) noexcept {
  // Never touch more than the stack has left below this frame (minus a margin for the calls that
  // follow): sanitizer runtimes, for one, keep hundreds of KiB of their own state on each thread's stack.
  constexpr std::size_t kMarginBytes = 64 * 1024;
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) return 0;
  void* stack_low = nullptr;
  std::size_t stack_size = 0;
  const bool known = pthread_attr_getstack(&attr, &stack_low, &stack_size) == 0;
  pthread_attr_destroy(&attr);
  if (!known) return 0;
  char here = 0;
  const auto used_top = reinterpret_cast<std::uintptr_t>(&here);
  const auto low = reinterpret_cast<std::uintptr_t>(stack_low);
  const std::size_t left = used_top > low + kMarginBytes ? used_top - low - kMarginBytes : 0;
  bytes = bytes < left ? bytes : left;
  if (bytes == 0) return 0;
  auto* stack = static_cast<volatile char*>(alloca(bytes));
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  for (std::size_t offset = 0; offset < bytes; offset += page) stack[offset] = 0;
  stack[bytes - 1] = 0;
  return bytes;
}

}  // namespace ballast::rt
