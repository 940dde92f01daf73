// The region preset: the paper's millimetre constants (section 3, "can be changed from experience") as a JSON file
// with units and comments, lengths given for a reference face and scaled to each face by its inter-ocular distance.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <string_view>

namespace facebooth::regions {

struct Preset {
  std::string name = "paper";
  double referenceIodMm = 63.0;  // the face the lengths below are written for (mm between the eye centres)
  // Every constant by "part.key" (e.g. "nose_bridge.half_width_mm": 3). Lengths end in _mm (scaled with the face),
  // angles in _deg, plain factors have no suffix.
  std::map<std::string, double> values;
  // The unit of every key ("mm", "deg" or "1"), as the built-in preset gives it (a file may repeat it; a different
  // unit is refused).
  std::map<std::string, std::string> units;
  // \throw InvalidInputError naming the missing key.
  double get(std::string_view key) const;
};

// The built-in preset (presets/paper.json compiled in, so the binary does not depend on its working directory).
const Preset& defaultPreset();
// Reads a preset file; keys it lacks take the default's values. \throw FileError (unreadable, malformed, a value
// that is not a number, an unknown key) naming the file and the key.
Preset readPreset(const std::filesystem::path& file);

}  // namespace facebooth::regions
