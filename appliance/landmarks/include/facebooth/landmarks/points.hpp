// The landmark table: dlib's 68 iBUG points plus the paper's extra points 68-73, each with a stable index, the
// paper's id, the side and a name, so that editing and measurement code names points instead of using bare numbers.
#pragma once

#include <array>
#include <string_view>

namespace facebooth::landmarks {

// The SUBJECT's side (anatomical convention): the subject's right is on the image's left in the centre camera.
enum class Side { None, Right, Left };

struct PointInfo {
  int index;                     // position in a LandmarkSet (0..kPointCount-1)
  int paperId;                   // the paper's facePts id (0..73); bilateral extras share one id
  Side side;                     // Side::None for midline points and for the 68 iBUG points (their name says it)
  std::string_view name;         // unique, snake_case, e.g. "nasion", "cheilion_r", "earlobe_l"
  std::string_view description;  // one line for reports and the README
};

inline constexpr int kDetectedCount = 68;  // iBUG points 0..67 (found by the 2D detector)
inline constexpr int kPointCount = 76;     // 68 + hairline x3 + earlobe x2 + malar x2 + submental

// The table in index order (points.cpp). pointTable()[i].index == i.
const std::array<PointInfo, kPointCount>& pointTable();
// \throw InvalidInputError for an index outside 0..kPointCount-1.
const PointInfo& pointInfo(int index);
// The index of a name ("nasion") -> 27. \throw InvalidInputError naming the unknown name.
int pointIndex(std::string_view name);
// The index of the paper's id and side: (71, Side::Left) -> kEarlobeLeft; ids 0..70 and 73 take Side::None.
// \throw InvalidInputError for an unknown combination.
int pointIndexOfPaperId(int paperId, Side side = Side::None);

// Named indices (iBUG 68-point numbering; "_r"/"_l" = the subject's right/left).
namespace pt {
inline constexpr int kJawRightEnd = 0;   // contour start at the subject's right ear level
inline constexpr int kMenton = 8;        // lowest contour point (chin)
inline constexpr int kJawLeftEnd = 16;
inline constexpr int kBrowRightOuter = 17;
inline constexpr int kBrowRightInner = 21;
inline constexpr int kBrowLeftInner = 22;
inline constexpr int kBrowLeftOuter = 26;
inline constexpr int kNasion = 27;       // the "mountain root" of the paper
inline constexpr int kDorsumUpper = 28;
inline constexpr int kDorsumLower = 29;
inline constexpr int kPronasale = 30;    // nose tip
inline constexpr int kSubalareRight = 31;  // alar base
inline constexpr int kSubnasale = 33;
inline constexpr int kSubalareLeft = 35;
inline constexpr int kExocanthionRight = 36;  // outer eye corner
inline constexpr int kEndocanthionRight = 39; // inner eye corner
inline constexpr int kEndocanthionLeft = 42;
inline constexpr int kExocanthionLeft = 45;
inline constexpr int kCheilionRight = 48;     // mouth corner
inline constexpr int kLabialeSuperius = 51;   // upper lip top (vermilion border, midline)
inline constexpr int kCheilionLeft = 54;
inline constexpr int kLabialeInferius = 57;   // lower lip bottom
inline constexpr int kStomionSuperius = 62;   // inner upper lip centre
inline constexpr int kStomionInferius = 66;   // inner lower lip centre
// The paper's extra points.
inline constexpr int kHairlineCentre = 68;  // paper 68 (trichion)
inline constexpr int kHairlineRight = 69;   // paper 69
inline constexpr int kHairlineLeft = 70;    // paper 70
inline constexpr int kEarlobeRight = 71;    // paper 71, subject's right
inline constexpr int kEarlobeLeft = 72;     // paper 71, subject's left
inline constexpr int kMalarRight = 73;      // paper 72 (apple-cheek centre), right
inline constexpr int kMalarLeft = 74;       // paper 72, left
inline constexpr int kSubmental = 75;       // paper 73 (double-chin centre)
}  // namespace pt

}  // namespace facebooth::landmarks
