#include "facebooth/capture/libcamera/trigger_mode.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

namespace facebooth::capture::lc {

namespace {

constexpr std::string_view kImx296 = "imx296";

bool startsWithNoCase(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() &&
         std::equal(prefix.begin(), prefix.end(), s.begin(), [](char a, char b) {
           return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
         });
}

std::string trimmed(std::string s) {
  const auto notSpace = [](unsigned char c) { return !std::isspace(c); };
  s.erase(s.begin(), std::find_if(s.begin(), s.end(), notSpace));
  s.erase(std::find_if(s.rbegin(), s.rend(), notSpace).base(), s.end());
  return s;
}

}  // namespace

std::filesystem::path triggerParameter(std::string_view model, const std::filesystem::path& sysfsRoot) {
  if (startsWithNoCase(model, kImx296)) return sysfsRoot / "module/imx296/parameters/trigger_mode";
  return {};
}

TriggerState triggerState(std::string_view model, const std::filesystem::path& sysfsRoot) {
  TriggerState state;
  state.parameter = triggerParameter(model, sysfsRoot);
  if (state.parameter.empty()) {
    state.detail = "libcamera 0.0.3 has no trigger control and sensor '" + std::string(model) +
                   "' has no known external-trigger switch (only the imx296's trigger_mode is supported)";
    return state;
  }
  std::error_code ec;
  if (!std::filesystem::exists(state.parameter, ec)) {
    state.detail = "the loaded imx296 driver has no trigger_mode parameter (" + state.parameter.string() +
                   " does not exist): external trigger needs the Raspberry Pi kernel's imx296 driver";
    return state;
  }
  std::ifstream in(state.parameter);
  std::string value;
  if (!in || !std::getline(in, value)) {
    state.mode = TriggerMode::Off;
    state.detail = "cannot read " + state.parameter.string() + ": " + std::strerror(errno);
    return state;
  }
  value = trimmed(value);
  if (value == "1") {
    state.mode = TriggerMode::On;
    state.detail = state.parameter.string() + " = 1";
  } else if (value == "0") {
    state.mode = TriggerMode::Off;
    state.detail = state.parameter.string() + " = 0";
  } else {
    state.mode = TriggerMode::Off;
    state.detail = state.parameter.string() + " holds '" + value + "', expected 0 or 1";
  }
  return state;
}

Status checkTriggerMode(const TriggerState& state, bool externalTrigger, std::string_view cameraName) {
  const std::string cam(cameraName);
  const std::string param = state.parameter.string();
  if (externalTrigger) {
    switch (state.mode) {
      case TriggerMode::On: return {};
      case TriggerMode::NotSupported:
        return makeError(Errc::Unsupported, cam + ": external trigger is not supported: " + state.detail);
      case TriggerMode::Off:
        return makeError(Errc::Unsupported,
                         cam + ": external trigger is off (" + state.detail + "); switch it on with `echo 1 | sudo tee " +
                             param + "` (applies from the next start), or at boot with `options imx296 trigger_mode=1` "
                             "in /etc/modprobe.d/imx296.conf (imx296.trigger_mode=1 on the kernel command line "
                             "when the driver is built in)");
    }
  }
  if (state.mode == TriggerMode::On)
    return makeError(Errc::Unsupported, cam + ": a free-running stream was asked for but the sensor waits for trigger "
                                              "edges (" + state.detail + "); switch the trigger off with `echo 0 | "
                                              "sudo tee " + param + "`, or configure externalTrigger = true");
  return {};
}

}  // namespace facebooth::capture::lc
