// Length units of mesh files, and the "auto" rule that recognises the unit of a head scan.
#pragma once

#include "facebooth/core/mesh.hpp"

#include <string>

namespace facebooth::io {

// The unit a file's coordinates are in. The product works in millimetres.
enum class Units {
  FormatDefault,  // the format's own unit: metres for glTF/GLB (the glTF spec), millimetres otherwise
  Millimetres,
  Centimetres,
  Metres,
  Inches,
  Auto,  // recognise the unit from the size of the head (guessUnits below)
};

// Millimetres per unit (1, 10, 1000, 25.4). \throw InvalidInputError for FormatDefault and Auto.
double millimetresPer(Units units);

struct UnitGuess {
  double mmPerUnit = 1;      // factor to apply to the file's coordinates
  double headSizeMm = 0;     // the head size measure after scaling (mm)
  bool standardUnit = true;  // false: no standard unit fitted, a free factor was chosen
  std::string sentence;      // e.g. "auto units: treated as metres (x1000): head size 122 mm"
};

// The "auto" units rule. Assumes the mesh is y-up (all our scans are) and shows a head, a face
// or a head with shoulders. Head size = the largest horizontal (x or z) extent of the vertices
// in the top 30 % of the mesh's height: on a full head that is the head length (front to back,
// ~180-220 mm), on a face mask the face breadth (~130-160 mm), on a half-head cut (fran_cut: x
// runs from the midline to the ear) the depth. x-extent alone, as first suggested, fails there:
// fran's half-head is 99 mm broad in x and its 360-degree scan 220 mm with hair.
// The rule tries the standard factors 1 (mm), 10 (cm), 25.4 (inch) and 1000 (m) and keeps the one
// whose head size lands in [kMinHeadSizeMm, kMaxHeadSizeMm], preferring the one nearest to
// kTypicalHeadSizeMm (in log scale); if none does, it scales freely so the head size becomes
// kTypicalHeadSizeMm (the Lee Perry-Smith scan, 4.25 units: inches would give a child's 108 mm).
// \throw InvalidInputError on a mesh without vertices or with zero height.
UnitGuess guessUnits(const Mesh& mesh);

inline constexpr double kMinHeadSizeMm = 113;  // between Lee-as-inches (108 mm, rejected) and fran_cut (119 mm)
inline constexpr double kMaxHeadSizeMm = 260;
inline constexpr double kTypicalHeadSizeMm = 185;
inline constexpr double kHeadTopFraction = 0.30;  // the "upper part": top 30 % of the y-range

}  // namespace facebooth::io
