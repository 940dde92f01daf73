// Where a camera sits in the booth (left / centre / right), from the booth's id rules.
#pragma once

#include "facebooth/core/result.hpp"

#include <span>
#include <string>
#include <string_view>

namespace facebooth::capture::lc {

// libcamera's properties::Location says Front / Back / External (the side of a phone), which cannot tell
// a booth position: every value maps to "". The position comes from rules on the camera id instead; a
// Raspberry Pi camera id names its CSI port's I2C bus ("/base/axi/pcie@120000/rp1/i2c@88000/imx296@1a"),
// so "i2c@88000" -> "left" is a stable rule.
struct LocationRule {
  std::string idContains;  // a substring of the libcamera camera id
  std::string location;    // "left", "centre" or "right"
};

// Errc::InvalidArgument naming the rule when a rule's substring is empty or its location is not one of
// "left", "centre", "right".
Status validateLocationRules(std::span<const LocationRule> rules);

// The location of the first rule whose substring occurs in `cameraId`, else "" (unknown).
std::string cameraLocation(std::string_view cameraId, std::span<const LocationRule> rules);

}  // namespace facebooth::capture::lc
