// The edit controls: what the doctor moves. One control per editable part of the paper (section 3), each with at
// most three sliders (the design card: 2-3 per region), every slider with a unit, a range, a default and a sign
// convention. Every control at its default is the identity, bit for bit (editor.hpp).
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace facebooth::edit {

struct SliderSpec {
  std::string name;         // "height"
  std::string unit;         // "mm" or "deg"
  double min = 0;
  double max = 0;
  double defaultValue = 0;  // the identity (0 for every displacement slider)
  bool geometry = false;    // true: the slider sizes the region (apple_cheeks.radius); it moves nothing by itself
  std::string description;  // what it does and which sign does what
};

struct ControlSpec {
  std::string name;         // "nose_bridge"
  std::string part;         // the region it edits (regions::partNames()); nose_tip_curvature edits nose_tip
  std::string paper;        // where the operator comes from ("3.7-3.8")
  std::string description;
  std::vector<SliderSpec> sliders;
  const SliderSpec& slider(std::string_view name) const;  // \throw InvalidInputError listing the sliders
};

// Every control, in the paper's order.
const std::vector<ControlSpec>& controls();
// \throw InvalidInputError naming the unknown control and listing the known ones.
const ControlSpec& control(std::string_view name);

}  // namespace facebooth::edit
