// Whether a sensor can expose on an external trigger edge, and whether that mode is switched on (sysfs).
#pragma once

#include "facebooth/core/result.hpp"

#include <filesystem>
#include <string>
#include <string_view>

namespace facebooth::capture::lc {

// libcamera 0.0.3 has no trigger control. The one sensor the booth triggers, the Raspberry Pi Global
// Shutter Camera (Sony IMX296), is switched to external-trigger mode by the Raspberry Pi kernel driver's
// module parameter /sys/module/imx296/parameters/trigger_mode (1 = expose on the XTR pin's edges).
enum class TriggerMode {
  NotSupported,  // the sensor (or its loaded driver) has no external-trigger mode
  Off,           // supported, currently free-running
  On,            // supported and armed: the sensor exposes only on trigger edges
};

struct TriggerState {
  TriggerMode mode = TriggerMode::NotSupported;
  std::filesystem::path parameter;  // the sysfs parameter file consulted (empty for sensors without one)
  std::string detail;               // why: the value read, the missing file, the unknown model
};

// The sysfs parameter that switches `model`'s trigger mode under `sysfsRoot` ("/sys" on a real system),
// or an empty path when the model has none. Models compare case-insensitively by prefix ("imx296").
std::filesystem::path triggerParameter(std::string_view model, const std::filesystem::path& sysfsRoot);

// Reads the trigger state of a sensor model. Never fails: an unreadable or odd parameter is reported as
// Off with the reason in `detail`.
TriggerState triggerState(std::string_view model, const std::filesystem::path& sysfsRoot);

// Ok when a stream with `externalTrigger` can run in `state`; else Errc::Unsupported whose message names
// `cameraName` and gives the exact command that fixes it (echo 1/0 > the parameter, or the modprobe option).
Status checkTriggerMode(const TriggerState& state, bool externalTrigger, std::string_view cameraName);

}  // namespace facebooth::capture::lc
