// Which clock a driver's frame timestamps come from, and conversion to CLOCK_MONOTONIC.
#pragma once

#include <cstdint>
#include <string_view>

namespace facebooth::capture::lc {

// V4L2 drivers stamp buffers with CLOCK_MONOTONIC (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC; unicam and the
// Pi 5 CFE do), which libcamera passes on as SensorTimestamp. Some kernels/drivers stamp CLOCK_BOOTTIME
// (it differs from MONOTONIC by the time spent suspended) or, rarely, CLOCK_REALTIME. libcamera does not
// say which, so the clock is told from the first frames: a timestamp is a few milliseconds old on its
// own clock.
enum class SensorClock { Unknown, Monotonic, Boottime, Realtime };

std::string_view sensorClockName(SensorClock clock);

// The three clocks read back to back (ns).
struct ClockSample {
  std::int64_t monotonicNs = 0;
  std::int64_t boottimeNs = 0;
  std::int64_t realtimeNs = 0;
};

// Reads CLOCK_MONOTONIC, CLOCK_BOOTTIME and CLOCK_REALTIME now.
ClockSample sampleClocks();

// The clock on which `timestampNs` is between 0 and `maxAgeNs` old at `now`, the youngest if several
// (MONOTONIC and BOOTTIME coincide on a machine that never slept; either is then right); Unknown if none.
SensorClock classifyTimestamp(std::int64_t timestampNs, const ClockSample& now,
                              std::int64_t maxAgeNs = 5'000'000'000);

// `timestampNs` on `clock` expressed on CLOCK_MONOTONIC, using the offsets between the clocks at `now`.
// Monotonic and Unknown are returned unchanged.
std::int64_t toMonotonicNs(std::int64_t timestampNs, SensorClock clock, const ClockSample& now);

}  // namespace facebooth::capture::lc
