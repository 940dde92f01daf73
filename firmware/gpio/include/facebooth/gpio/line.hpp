// GPIO output lines behind a small interface: a backend requests a set of lines on one chip,
// and one set() on that group is ONE write (one shared edge for every line that changes).
//
// Backends: MockChip/MockBackend (mock_chip.hpp, always built; the simulated booth runs on it)
// and GpiodBackend (gpiod_backend.hpp, libgpiod v1 character device).
//
// Values are LOGICAL: 1 = asserted/active, 0 = inactive. A line with activeLow = true is driven
// electrically low when asserted; the backends invert in software so that one bulk request may
// mix active-high and active-low lines.
//
// Errors: no exceptions; every operation returns Result/Status (facebooth/core/result.hpp).
// Ownership: a LineGroup owns its request; destroying it releases the lines (levels are left as
// they were last driven — drive the safe state before).
#pragma once

#include "facebooth/core/result.hpp"

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace facebooth::gpio {

// One GPIO line as the board wires it.
struct LineSpec {
  std::string chip;       // chip name ("gpiochip4"), path ("/dev/gpiochip4"), label or number
  unsigned offset = 0;    // line offset on that chip
  bool activeLow = false; // true: asserted = electrically low
  std::string consumer;   // the label the line is requested under ("cam_left_trigger"); also
                          // the name used in error messages
};

// "line 17 (cam_left_trigger) on gpiochip0" — how every message names a line.
std::string describe(const LineSpec& line);

// One level change of one line, as recorded by a backend or a recorder.
struct Edge {
  std::string chip;       // chip name the line belongs to
  unsigned offset = 0;
  std::string consumer;   // the requester's label for that line
  int value = 0;          // new logical value (1 = asserted)
  int level = 0;          // new electrical level (value XOR activeLow)
  std::int64_t tNs = 0;   // CLOCK_MONOTONIC time measured right after the write (ns)
  std::uint64_t write = 0;  // id of the write that made the edge; edges of one bulk write share it
};

// CLOCK_MONOTONIC now, in nanoseconds.
std::int64_t monotonicNs();

// A set of output lines requested together on one chip.
class LineGroup {
 public:
  virtual ~LineGroup() = default;
  LineGroup() = default;
  LineGroup(const LineGroup&) = delete;
  LineGroup& operator=(const LineGroup&) = delete;

  // The lines, in request order (the order of values in set()/get()).
  virtual std::span<const LineSpec> lines() const = 0;

  // Writes all lines in ONE operation (logical values, one per line, 0 or nonzero).
  // Returns the CLOCK_MONOTONIC time (ns) measured right after the write returned.
  // Errors: InvalidArgument (wrong count, released group), Io (the write failed; no line changed).
  virtual Result<std::int64_t> set(std::span<const int> values) = 0;

  // Reads back the logical values (for outputs: what the chip reports as driven).
  virtual Result<std::vector<int>> get() = 0;

  // Releases the lines (idempotent). Later set()/get() fail with InvalidArgument.
  virtual void release() = 0;
  virtual bool released() const = 0;
};

// Something that hands out output lines: a real chip driver or the mock.
class GpioBackend {
 public:
  virtual ~GpioBackend() = default;
  GpioBackend() = default;
  GpioBackend(const GpioBackend&) = delete;
  GpioBackend& operator=(const GpioBackend&) = delete;

  // Backend name for logs ("mock", "gpiod").
  virtual std::string_view name() const = 0;

  // Requests all `lines` as outputs in one request, driven to `initial` (logical; one per line).
  // All lines must be on the same chip (same `chip` string) and have distinct offsets.
  // Errors: InvalidArgument (empty, mixed chips, duplicate or out-of-range offset, size mismatch),
  // NotFound (no such chip), Busy (a line is held by another consumer; the message names the
  // line and the holder), Io (the OS refused).
  virtual Result<std::unique_ptr<LineGroup>> requestOutputs(std::span<const LineSpec> lines,
                                                            std::span<const int> initial) = 0;
};

// Checks what every backend checks before talking to a chip (non-empty, one chip, distinct
// offsets, matching value count). Shared by the backends so their messages agree.
Status validateRequest(std::span<const LineSpec> lines, std::span<const int> initial);

}  // namespace facebooth::gpio
