#include "facebooth/capture/libcamera/sensor_clock.hpp"

#include <ctime>

namespace facebooth::capture::lc {

namespace {

std::int64_t nowNs(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

}  // namespace

std::string_view sensorClockName(SensorClock clock) {
  switch (clock) {
    case SensorClock::Unknown: return "unknown";
    case SensorClock::Monotonic: return "CLOCK_MONOTONIC";
    case SensorClock::Boottime: return "CLOCK_BOOTTIME";
    case SensorClock::Realtime: return "CLOCK_REALTIME";
  }
  return "unknown";
}

ClockSample sampleClocks() {
  ClockSample s;
  s.monotonicNs = nowNs(CLOCK_MONOTONIC);
  s.boottimeNs = nowNs(CLOCK_BOOTTIME);
  s.realtimeNs = nowNs(CLOCK_REALTIME);
  return s;
}

SensorClock classifyTimestamp(std::int64_t timestampNs, const ClockSample& now, std::int64_t maxAgeNs) {
  SensorClock best = SensorClock::Unknown;
  std::int64_t bestAge = 0;
  // Ties go to the earlier entry: MONOTONIC is what V4L2 promises.
  for (auto [clock, clockNow] : {std::pair{SensorClock::Monotonic, now.monotonicNs},
                                 std::pair{SensorClock::Boottime, now.boottimeNs},
                                 std::pair{SensorClock::Realtime, now.realtimeNs}}) {
    const std::int64_t age = clockNow - timestampNs;
    if (age < 0 || age > maxAgeNs) continue;
    if (best == SensorClock::Unknown || age < bestAge) {
      best = clock;
      bestAge = age;
    }
  }
  return best;
}

std::int64_t toMonotonicNs(std::int64_t timestampNs, SensorClock clock, const ClockSample& now) {
  switch (clock) {
    case SensorClock::Boottime: return timestampNs - (now.boottimeNs - now.monotonicNs);
    case SensorClock::Realtime: return timestampNs - (now.realtimeNs - now.monotonicNs);
    default: return timestampNs;
  }
}

}  // namespace facebooth::capture::lc
