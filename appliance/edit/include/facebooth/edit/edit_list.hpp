// The non-destructive edit: a list of slider settings. The edited mesh is a pure function of the original scan and
// this list (editor.hpp); the list is what sessions store and what undo/redo walk. edits.json is its file.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace facebooth::edit {

struct SliderSetting {
  std::string control;  // controls.hpp name
  std::string slider;
  double value = 0;     // in the slider's unit
  bool operator==(const SliderSetting&) const = default;
};

// Settings in the order they were made; a later setting of the same slider replaces an earlier one.
using EditList = std::vector<SliderSetting>;

// What a list amounts to: every control's slider values (defaults where unset), clamped to the ranges.
struct EditState {
  std::map<std::string, std::map<std::string, double>> values;  // control -> slider -> value (every slider)
  std::vector<std::string> clamped;                              // "nose_bridge.height=9 clamped to 4 mm"
  // A control is active when one of its displacement sliders differs from its default (geometry sliders such as
  // apple_cheeks.radius alone move nothing). Inactive controls take no part in the solve.
  bool active(const std::string& control) const;
  double value(const std::string& control, const std::string& slider) const;
};

// Resolves a list. Unknown controls/sliders and non-finite values: \throw InvalidInputError naming them.
// Values outside a slider's range are clamped and reported in EditState::clamped.
EditState resolve(const EditList& edits);

// "CONTROL.SLIDER=VALUE" (the CLI's --set). \throw InvalidInputError with the expected form.
SliderSetting parseSetting(std::string_view text);
std::string formatSetting(const SliderSetting& setting);  // the inverse ("nose_bridge.height=2")

// edits.json: {"format": "facebooth-edits", "version": 1, "preset": NAME, "edits": [{"control", "slider",
// "value", "unit"}...]}. Parsing is strict (FileError naming the entry); write it with io::writeFileAtomically.
std::string formatEdits(const EditList& edits, std::string_view presetName);
EditList parseEdits(std::string_view jsonText, const std::filesystem::path& sourceName,
                    std::string* presetName = nullptr);
EditList readEdits(const std::filesystem::path& file, std::string* presetName = nullptr);

}  // namespace facebooth::edit
