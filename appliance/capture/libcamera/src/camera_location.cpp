#include "facebooth/capture/libcamera/camera_location.hpp"

#include <string>

namespace facebooth::capture::lc {

Status validateLocationRules(std::span<const LocationRule> rules) {
  for (std::size_t i = 0; i < rules.size(); ++i) {
    const LocationRule& r = rules[i];
    const std::string which = "camera location rule " + std::to_string(i) + " ('" + r.idContains + "' -> '" +
                              r.location + "')";
    if (r.idContains.empty())
      return makeError(Errc::InvalidArgument, which + ": the id substring is empty, it would match every camera");
    if (r.location != "left" && r.location != "centre" && r.location != "right")
      return makeError(Errc::InvalidArgument, which + ": the location must be \"left\", \"centre\" or \"right\"");
  }
  return {};
}

std::string cameraLocation(std::string_view cameraId, std::span<const LocationRule> rules) {
  for (const LocationRule& r : rules)
    if (!r.idContains.empty() && cameraId.find(r.idContains) != std::string_view::npos) return r.location;
  return {};
}

}  // namespace facebooth::capture::lc
