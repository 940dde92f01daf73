// Edit lists: resolution against the control table, the --set syntax and edits.json.
#include "facebooth/edit/edit_list.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/edit/controls.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace facebooth::edit {
namespace {

using nlohmann::json;
constexpr const char* kFormat = "facebooth-edits";
constexpr int kVersion = 1;

std::string number(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

bool EditState::active(const std::string& controlName) const {
  const ControlSpec& spec = control(controlName);
  auto it = values.find(controlName);
  if (it == values.end()) return false;
  for (const SliderSpec& s : spec.sliders) {
    if (s.geometry) continue;
    auto v = it->second.find(s.name);
    if (v != it->second.end() && v->second != s.defaultValue) return true;
  }
  return false;
}

double EditState::value(const std::string& controlName, const std::string& slider) const {
  auto it = values.find(controlName);
  if (it != values.end()) {
    auto v = it->second.find(slider);
    if (v != it->second.end()) return v->second;
  }
  return control(controlName).slider(slider).defaultValue;
}

EditState resolve(const EditList& edits) {
  EditState state;
  for (const ControlSpec& c : controls())
    for (const SliderSpec& s : c.sliders) state.values[c.name][s.name] = s.defaultValue;
  std::map<std::string, std::string> clampedBy;  // the last clamp per slider (a later setting may undo it)
  for (const SliderSetting& e : edits) {
    const SliderSpec& s = control(e.control).slider(e.slider);
    if (!std::isfinite(e.value))
      throw InvalidInputError(e.control + "." + e.slider + ": the value is not a finite number");
    const double v = std::clamp(e.value, s.min, s.max);
    const std::string key = e.control + "." + e.slider;
    if (v != e.value)
      clampedBy[key] = key + "=" + number(e.value) + " clamped to " + number(v) + " " + s.unit + " (range " +
                       number(s.min) + ".." + number(s.max) + ")";
    else
      clampedBy.erase(key);
    state.values[e.control][e.slider] = v;
  }
  for (auto& [key, message] : clampedBy) state.clamped.push_back(message);
  return state;
}

SliderSetting parseSetting(std::string_view text) {
  const auto fail = [&](const std::string& why) -> SliderSetting {
    throw InvalidInputError("'" + std::string(text) + "': " + why +
                            " (expected CONTROL.SLIDER=VALUE, e.g. nose_bridge.height=1.5; `facebooth controls` "
                            "lists them)");
  };
  const auto eq = text.find('=');
  if (eq == std::string_view::npos) return fail("no '='");
  const std::string_view name = text.substr(0, eq);
  const auto dot = name.find('.');
  if (dot == std::string_view::npos || dot == 0 || dot + 1 == name.size()) return fail("no CONTROL.SLIDER");
  SliderSetting s;
  s.control = std::string(name.substr(0, dot));
  s.slider = std::string(name.substr(dot + 1));
  const std::string valueText(text.substr(eq + 1));
  std::size_t used = 0;
  try {
    s.value = std::stod(valueText, &used);
  } catch (const std::exception&) {
    return fail("the value is not a number");
  }
  if (used != valueText.size() || !std::isfinite(s.value)) return fail("the value is not a finite number");
  control(s.control).slider(s.slider);  // names checked here, with the lists in the message
  return s;
}

std::string formatSetting(const SliderSetting& setting) {
  return setting.control + "." + setting.slider + "=" + number(setting.value);
}

std::string formatEdits(const EditList& edits, std::string_view presetName) {
  json list = json::array();
  for (const SliderSetting& e : edits)
    list.push_back({{"control", e.control},
                    {"slider", e.slider},
                    {"value", e.value},
                    {"unit", control(e.control).slider(e.slider).unit}});
  json doc = {{"format", kFormat}, {"version", kVersion}, {"preset", std::string(presetName)}, {"edits", list}};
  return doc.dump(2) + "\n";
}

EditList parseEdits(std::string_view jsonText, const std::filesystem::path& sourceName, std::string* presetName) {
  json doc;
  try {
    doc = json::parse(jsonText);
  } catch (const json::parse_error& e) {
    throw FileError(sourceName, std::string("not valid JSON: ") + e.what());
  }
  const auto need = [&](const json& obj, const char* key, const std::string& where) -> const json& {
    if (!obj.is_object() || !obj.contains(key))
      throw FileError(sourceName, where + ": missing key \"" + key + "\"");
    return obj.at(key);
  };
  const json& format = need(doc, "format", "top level");
  if (!format.is_string() || format.get<std::string>() != kFormat)
    throw FileError(sourceName, std::string("not an edit list (format is not \"") + kFormat + "\")");
  const json& version = need(doc, "version", "top level");
  if (!version.is_number_integer() || version.get<int>() != kVersion)
    throw FileError(sourceName, "unsupported version (this build reads version " + std::to_string(kVersion) + ")");
  if (presetName) {
    const json& p = need(doc, "preset", "top level");
    *presetName = p.is_string() ? p.get<std::string>() : "";
  }
  const json& list = need(doc, "edits", "top level");
  if (!list.is_array()) throw FileError(sourceName, "\"edits\" is not a list");
  EditList edits;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string where = "edits[" + std::to_string(i) + "]";
    const json& c = need(list[i], "control", where);
    const json& s = need(list[i], "slider", where);
    const json& v = need(list[i], "value", where);
    if (!c.is_string() || !s.is_string() || !v.is_number())
      throw FileError(sourceName, where + ": control and slider must be strings, value a number");
    SliderSetting e{c.get<std::string>(), s.get<std::string>(), v.get<double>()};
    try {
      control(e.control).slider(e.slider);
    } catch (const InvalidInputError& err) {
      throw FileError(sourceName, where + ": " + err.what());
    }
    if (!std::isfinite(e.value)) throw FileError(sourceName, where + ": the value is not finite");
    edits.push_back(std::move(e));
  }
  return edits;
}

EditList readEdits(const std::filesystem::path& file, std::string* presetName) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw FileError(file, "cannot open the edit list");
  std::stringstream ss;
  ss << in.rdbuf();
  return parseEdits(ss.str(), file, presetName);
}

}  // namespace facebooth::edit
