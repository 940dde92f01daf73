// One function per part of the paper's section 3 (private; selectRegion dispatches by name). Each takes the face,
// the preset and the geometry sliders, and returns the part's Region (unavailable with a reason, never throws for a
// missing landmark).
#pragma once

#include "facebooth/regions/regions.hpp"

namespace facebooth::regions::detail {

Region selectEyes(const FaceContext& face, const Preset& preset, const GeometrySliders& sliders);  // eyes.cpp
Region selectNoseBridge(const FaceContext& face, const Preset& preset);                            // nose.cpp
Region selectNoseTip(const FaceContext& face, const Preset& preset);                               // nose.cpp
Region selectAlae(const FaceContext& face, const Preset& preset);                                  // nose.cpp
Region selectUpperLip(const FaceContext& face, const Preset& preset);                              // mouth.cpp
Region selectLowerLip(const FaceContext& face, const Preset& preset);                              // mouth.cpp
Region selectForehead(const FaceContext& face, const Preset& preset);                              // forehead.cpp
Region selectMasseter(const FaceContext& face, const Preset& preset);                              // face_parts.cpp
Region selectAppleCheeks(const FaceContext& face, const Preset& preset,
                         const GeometrySliders& sliders);                // face_parts.cpp
Region selectChin(const FaceContext& face, const Preset& preset);        // face_parts.cpp
Region selectDoubleChin(const FaceContext& face, const Preset& preset);  // face_parts.cpp

}  // namespace facebooth::regions::detail
