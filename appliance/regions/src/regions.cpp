// selectRegion: the part names and the dispatch to each part's selection.
#include "facebooth/regions/regions.hpp"

#include "facebooth/core/error.hpp"
#include "parts.hpp"

namespace facebooth::regions {

const std::vector<std::string>& partNames() {
  static const std::vector<std::string> names{"eyes",         "nose_bridge", "nose_tip",   "alae",
                                              "upper_lip",    "lower_lip",   "forehead",   "masseter",
                                              "apple_cheeks", "chin",        "double_chin"};
  return names;
}

Region selectRegion(std::string_view part, const FaceContext& face, const Preset& preset,
                    const GeometrySliders& sliders) {
  if (face.mesh == nullptr || face.V.rows() != face.mesh->V.rows())
    throw InvalidInputError("selectRegion: the face context is not built (makeFaceContext)");
  using namespace detail;
  if (part == "eyes") return selectEyes(face, preset, sliders);
  if (part == "nose_bridge") return selectNoseBridge(face, preset);
  if (part == "nose_tip") return selectNoseTip(face, preset);
  if (part == "alae") return selectAlae(face, preset);
  if (part == "upper_lip") return selectUpperLip(face, preset);
  if (part == "lower_lip") return selectLowerLip(face, preset);
  if (part == "forehead") return selectForehead(face, preset);
  if (part == "masseter") return selectMasseter(face, preset);
  if (part == "apple_cheeks") return selectAppleCheeks(face, preset, sliders);
  if (part == "chin") return selectChin(face, preset);
  if (part == "double_chin") return selectDoubleChin(face, preset);
  std::string all;
  for (const auto& n : partNames()) all += (all.empty() ? "" : ", ") + n;
  throw InvalidInputError("unknown region part '" + std::string(part) + "' (parts: " + all + ")");
}

}  // namespace facebooth::regions
