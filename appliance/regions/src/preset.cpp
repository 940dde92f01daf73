// The region preset: parsing presets/paper.json (compiled in) and partial override files.
#include "facebooth/regions/preset.hpp"

#include "facebooth/core/error.hpp"
#include "preset_source.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace facebooth::regions {
namespace {

using nlohmann::json;

std::string unitOfKey(const std::string& key) {
  const auto endsWith = [&key](std::string_view s) {
    return key.size() >= s.size() && key.compare(key.size() - s.size(), s.size(), s) == 0;
  };
  if (endsWith("_mm")) return "mm";
  if (endsWith("_deg")) return "deg";
  return "1";
}

// Lengths that must be positive for a box to exist (the others, e.g. eyes.n1_mm, are signed offsets).
bool mustBePositive(const std::string& key) {
  for (const char* s : {"half_width", "radius", "z_half", "z0_mm", "seed_max", "ring_mm", "reference_iod"})
    if (key.find(s) != std::string::npos) return true;
  return false;
}

void checkValue(const std::string& key, double v, const std::filesystem::path& file) {
  const auto fail = [&](const std::string& why) { throw FileError(file, "\"" + key + "\": " + why); };
  if (!std::isfinite(v)) fail("is not a finite number");
  const std::string unit = unitOfKey(key);
  if (unit == "deg" && (v <= 0 || v > 180)) fail("an angle must lie in (0, 180] degrees, got " + std::to_string(v));
  if (key.find("confidence") != std::string::npos && (v < 0 || v > 1))
    fail("a confidence must lie in [0, 1], got " + std::to_string(v));
  if (mustBePositive(key) && v <= 0) fail("must be positive, got " + std::to_string(v));
  if (key.find("ring_min_edges") != std::string::npos && (v < 1 || v != std::floor(v)))
    fail("must be a whole number >= 1, got " + std::to_string(v));
}

// One entry: a number, or {"value": number, "unit": "...", "eq": "...", "comment": "..."}.
double entryValue(const json& e, const std::string& key, const std::string& expectedUnit,
                  const std::filesystem::path& file) {
  double v = 0;
  if (e.is_number()) {
    v = e.get<double>();
  } else if (e.is_object()) {
    for (const auto& [k, item] : e.items()) {
      if (k != "value" && k != "unit" && k != "eq" && k != "comment")
        throw FileError(file, "\"" + key + "\": unknown field \"" + k + "\" (value, unit, eq, comment)");
      if (k != "value" && !item.is_string()) throw FileError(file, "\"" + key + "." + k + "\": is not a string");
    }
    if (!e.contains("value")) throw FileError(file, "\"" + key + "\": has no \"value\"");
    if (!e["value"].is_number()) throw FileError(file, "\"" + key + ".value\": is not a number");
    v = e["value"].get<double>();
    if (e.contains("unit") && e["unit"].get<std::string>() != expectedUnit)
      throw FileError(file, "\"" + key + "\": unit \"" + e["unit"].get<std::string>() +
                                "\" where the preset's unit is \"" + expectedUnit + "\"");
  } else {
    throw FileError(file, "\"" + key + "\": is not a number or a {\"value\": ...} object");
  }
  checkValue(key, v, file);
  return v;
}

json parseJson(const std::string& text, const std::filesystem::path& file) {
  try {
    json j = json::parse(text);
    if (!j.is_object()) throw FileError(file, "the preset is not a JSON object");
    return j;
  } catch (const json::parse_error& e) {
    throw FileError(file, std::string("malformed JSON: ") + e.what());
  }
}

// Applies a parsed file to `preset`. With `defining` (the built-in preset) every key is new; otherwise only keys the
// built-in preset has are accepted.
void apply(const json& j, Preset& preset, const std::filesystem::path& file, bool defining) {
  for (const auto& [section, body] : j.items()) {
    if (section == "name") {
      if (!body.is_string()) throw FileError(file, "\"name\": is not a string");
      preset.name = body.get<std::string>();
      continue;
    }
    if (section == "reference_iod_mm") {
      preset.referenceIodMm = entryValue(body, section, "mm", file);
      continue;
    }
    if (!body.is_object()) throw FileError(file, "\"" + section + "\": unknown key (not a part's section)");
    for (const auto& [name, entry] : body.items()) {
      const std::string key = section + "." + name;
      if (defining) {
        const std::string unit = unitOfKey(key);
        if (entry.is_object() && entry.contains("unit") && entry["unit"].is_string() &&
            entry["unit"].get<std::string>() != unit)
          throw FileError(file, "\"" + key + "\": unit \"" + entry["unit"].get<std::string>() +
                                    "\" does not match the key's suffix (" + unit + ")");
        preset.units[key] = unit;
      } else if (!preset.values.count(key)) {
        throw FileError(file, "\"" + key + "\": unknown key (not in the built-in preset)");
      }
      preset.values[key] = entryValue(entry, key, preset.units.at(key), file);
    }
  }
}

}  // namespace

double Preset::get(std::string_view key) const {
  const auto it = values.find(std::string(key));
  if (it == values.end())
    throw InvalidInputError("region preset '" + name + "' has no value \"" + std::string(key) + "\"");
  return it->second;
}

const Preset& defaultPreset() {
  static const Preset preset = [] {
    Preset p;
    p.values.clear();
    apply(parseJson(detail::kPaperPresetJson, detail::kPaperPresetFile), p, detail::kPaperPresetFile, true);
    return p;
  }();
  return preset;
}

Preset readPreset(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileError(file, "cannot open the region preset");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw FileError(file, "cannot read the region preset");
  Preset p = defaultPreset();
  p.name = file.stem().string();
  apply(parseJson(ss.str(), file), p, file, false);
  return p;
}

}  // namespace facebooth::regions
