// The control table (controls.hpp). Ranges are what a consultation needs and what the quality tests hold at the
// extremes (no folded triangle on the shared scans); "+" is always the direction the description names first.
#include "facebooth/edit/controls.hpp"

#include "facebooth/core/error.hpp"

namespace facebooth::edit {
namespace {

SliderSpec mm(std::string name, double min, double max, std::string description) {
  return {std::move(name), "mm", min, max, 0.0, false, std::move(description)};
}
SliderSpec deg(std::string name, double min, double max, std::string description) {
  return {std::move(name), "deg", min, max, 0.0, false, std::move(description)};
}

std::vector<ControlSpec> makeControls() {
  std::vector<ControlSpec> c;
  c.push_back({"eyes", "eyes", "3.1-3.3",
               "Upper lids: the lid curve through 36-39 (42-45) is refitted with its middle points 37, 38 (43, 44) "
               "moved up, the lid band follows the new parabola",
               {mm("size", -1.5, 2.5, "both eyes: + opens the lids (larger eyes), - closes them; mm at the lid centre"),
                mm("right", -1.0, 1.0, "the subject's right eye only, added to size"),
                mm("left", -1.0, 1.0, "the subject's left eye only, added to size")}});
  c.push_back({"nose_bridge", "nose_bridge", "3.4-3.8",
               "The dorsum profile (regions I and II) in the sagittal plane of the line nasion-tip",
               {mm("height", -2.0, 4.0, "+ raises the dorsum out of the face, perpendicular to the nasion-tip line"),
                deg("tilt", -5.0, 5.0, "rotation of the dorsum about the nasion: + brings its lower end forward")}});
  c.push_back({"nose_tip", "nose_tip", "3.9-3.10",
               "The tip (weighted toward pronasale 30)",
               {mm("projection", -3.0, 3.0, "+ moves the tip forward (face z)"),
                deg("rotation", -10.0, 10.0, "rotation about the alar-base axis: + turns the tip up"),
                mm("size", -1.5, 1.5, "+ swells the tip along its normals, - shrinks it")}});
  c.push_back({"nose_tip_curvature", "nose_tip", "3.9 (p1)",
               "The tip's sagittal curvature: a parabola in y-z centred on pronasale",
               {mm("curvature", -1.5, 1.5, "+ a more pointed tip profile, - a rounder, flatter one (mm at 30)")}});
  c.push_back({"alae", "alae", "3.9-3.10 (built from 31, 35)",
               "The nose wings along their normals",
               {mm("width", -2.0, 2.0, "+ wider wings, - narrower")}});
  // The lip fullness ends at +2.5 mm: its profile brings the lip's borders forward by 7/8 of the crest (operators.cpp,
  // lipBulge), 2.2 mm there, about the projection slider's end; at +3 mm (2.6 at the borders) the ICT scan's lower
  // lip, whose contact line runs along an open mouth, pushed the upper lip's inner rim over (one triangle folded).
  c.push_back({"upper_lip", "upper_lip", "3.11-3.12",
               "Upper vermilion between the mouth corners",
               {mm("fullness", -1.5, 2.5, "+ a fuller lip: the y-z profile's parabola bulges forward (mm at its crest)"),
                mm("projection", -2.0, 2.0, "+ moves the lip forward (face z)")}});
  c.push_back({"lower_lip", "lower_lip", "3.13-3.14",
               "Lower vermilion between the mouth corners",
               {mm("fullness", -1.5, 2.5, "+ a fuller lip: the y-z profile's parabola bulges forward (mm at its crest)"),
                mm("projection", -2.0, 2.0, "+ moves the lip forward (face z)")}});
  c.push_back({"forehead", "forehead", "section 3, forehead (cross)",
               "The cross-shaped forehead region along its normals",
               {mm("vertical", -2.0, 4.0, "the vertical bar: + fuller, - flatter"),
                mm("horizontal", -2.0, 4.0, "the horizontal bar: + fuller, - flatter")}});
  c.push_back({"masseter", "masseter", "section 3, masseter",
               "The jaw angle (masseter) along its normals: - is the 'slim face' edit",
               {mm("right", -4.0, 2.0, "the subject's right jaw angle: - slimmer, + fuller"),
                mm("left", -4.0, 2.0, "the subject's left jaw angle: - slimmer, + fuller")}});
  c.push_back({"apple_cheeks", "apple_cheeks", "section 3, apple cheeks",
               "A dome on each malar point (73, 74) along the normals",
               {{"radius", "mm", 8.0, 20.0, 12.0, true, "the dome's radius around the malar point (sizes the region)"},
                mm("right", -2.0, 4.0, "the subject's right cheek: + fuller (mm at the centre)"),
                mm("left", -2.0, 4.0, "the subject's left cheek: + fuller (mm at the centre)")}});
  c.push_back({"chin", "chin", "section 3, chin",
               "The chin around menton (8)",
               {mm("projection", -3.0, 5.0, "+ a more projected chin (along its normals)"),
                mm("length", -3.0, 5.0, "+ a longer chin: moves it down (face -y)")}});
  c.push_back({"double_chin", "double_chin", "section 3, double chin",
               "The submental fullness around 75 along the normals",
               {mm("reduction", -2.0, 5.0, "+ removes fullness (moves the skin inward), - adds it")}});
  return c;
}

}  // namespace

const SliderSpec& ControlSpec::slider(std::string_view sliderName) const {
  std::string known;
  for (const SliderSpec& s : sliders) {
    if (s.name == sliderName) return s;
    known += (known.empty() ? "" : ", ") + s.name;
  }
  throw InvalidInputError("control '" + name + "' has no slider '" + std::string(sliderName) + "' (sliders: " +
                          known + ")");
}

const std::vector<ControlSpec>& controls() {
  static const std::vector<ControlSpec> table = makeControls();
  return table;
}

const ControlSpec& control(std::string_view name) {
  std::string known;
  for (const ControlSpec& c : controls()) {
    if (c.name == name) return c;
    known += (known.empty() ? "" : ", ") + c.name;
  }
  throw InvalidInputError("unknown control '" + std::string(name) + "' (controls: " + known + ")");
}

}  // namespace facebooth::edit
