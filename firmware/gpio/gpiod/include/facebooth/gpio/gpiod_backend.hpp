// GpiodBackend: output lines on a Linux GPIO character device through libgpiod v1 (1.6).
//
// Supports: chips looked up by name ("gpiochip4"), path ("/dev/gpiochip4"), label
// ("pinctrl-rp1") or number ("4") — gpiod_chip_open_lookup; one bulk output request per
// LineGroup, so one set() is one GPIOHANDLE_SET_LINE_VALUES ioctl (one shared edge); per-line
// active-low handled in software (the kernel v1 handle applies one flag set to the whole bulk).
// The request's consumer label is the distinct LineSpec::consumer labels joined with '+',
// cut to the kernel's 31 characters.
// Does not do: input lines, edge events, bias/drive flags, line lookup by name.
// Errors (no exceptions): missing chip -> NotFound naming it; EBUSY -> Busy "line 17
// (cam_left_trigger) on gpiochip0 is in use by <consumer>"; EACCES -> Io with a hint about the
// gpio group (firmware/board/udev); offset beyond the chip -> InvalidArgument.
#pragma once

#include "facebooth/gpio/line.hpp"

namespace facebooth::gpio {

class GpiodBackend final : public GpioBackend {
 public:
  std::string_view name() const override { return "gpiod"; }
  Result<std::unique_ptr<LineGroup>> requestOutputs(std::span<const LineSpec> lines,
                                                    std::span<const int> initial) override;
};

// Chip label as the kernel reports it (e.g. "gpio-sim.0-node0"), or NotFound/Io.
Result<std::string> chipLabel(const std::string& chip);

// Number of lines the chip has, or NotFound/Io.
Result<unsigned> chipLineCount(const std::string& chip);

}  // namespace facebooth::gpio
