// The landmark table (iBUG 300-W 68-point markup, names after Farkas' anthropometric points where one exists).
#include "facebooth/landmarks/points.hpp"

#include "facebooth/core/error.hpp"

#include <string>

namespace facebooth::landmarks {
namespace {

using S = Side;
constexpr std::array<PointInfo, kPointCount> kTable{{
    {0, 0, S::None, "jaw_r_0", "jaw contour, subject's right, at ear level"},
    {1, 1, S::None, "jaw_r_1", "jaw contour, right"},
    {2, 2, S::None, "jaw_r_2", "jaw contour, right"},
    {3, 3, S::None, "jaw_r_3", "jaw contour, right, above the jaw angle"},
    {4, 4, S::None, "jaw_r_4", "jaw contour, right, at the jaw angle (gonion region)"},
    {5, 5, S::None, "jaw_r_5", "jaw contour, right"},
    {6, 6, S::None, "jaw_r_6", "jaw contour, right"},
    {7, 7, S::None, "jaw_r_7", "jaw contour, right, beside the chin"},
    {8, 8, S::None, "menton", "lowest point of the chin contour"},
    {9, 9, S::None, "jaw_l_7", "jaw contour, left, beside the chin"},
    {10, 10, S::None, "jaw_l_6", "jaw contour, left"},
    {11, 11, S::None, "jaw_l_5", "jaw contour, left"},
    {12, 12, S::None, "jaw_l_4", "jaw contour, left, at the jaw angle (gonion region)"},
    {13, 13, S::None, "jaw_l_3", "jaw contour, left, above the jaw angle"},
    {14, 14, S::None, "jaw_l_2", "jaw contour, left"},
    {15, 15, S::None, "jaw_l_1", "jaw contour, left"},
    {16, 16, S::None, "jaw_l_0", "jaw contour, subject's left, at ear level"},
    {17, 17, S::None, "brow_r_outer", "right eyebrow, outer end"},
    {18, 18, S::None, "brow_r_3", "right eyebrow"},
    {19, 19, S::None, "brow_r_2", "right eyebrow, middle"},
    {20, 20, S::None, "brow_r_1", "right eyebrow"},
    {21, 21, S::None, "brow_r_inner", "right eyebrow, inner end"},
    {22, 22, S::None, "brow_l_inner", "left eyebrow, inner end"},
    {23, 23, S::None, "brow_l_1", "left eyebrow"},
    {24, 24, S::None, "brow_l_2", "left eyebrow, middle"},
    {25, 25, S::None, "brow_l_3", "left eyebrow"},
    {26, 26, S::None, "brow_l_outer", "left eyebrow, outer end"},
    {27, 27, S::None, "nasion", "deepest point of the nasal root (the paper's mountain root)"},
    {28, 28, S::None, "dorsum_upper", "nasal dorsum, upper"},
    {29, 29, S::None, "dorsum_lower", "nasal dorsum, lower"},
    {30, 30, S::None, "pronasale", "nose tip"},
    {31, 31, S::None, "subalare_r", "right alar base"},
    {32, 32, S::None, "nostril_r", "right nostril, lower edge"},
    {33, 33, S::None, "subnasale", "junction of the columella and the upper lip"},
    {34, 34, S::None, "nostril_l", "left nostril, lower edge"},
    {35, 35, S::None, "subalare_l", "left alar base"},
    {36, 36, S::None, "exocanthion_r", "right eye, outer corner"},
    {37, 37, S::None, "upper_lid_r_outer", "right upper eyelid, outer"},
    {38, 38, S::None, "upper_lid_r_inner", "right upper eyelid, inner"},
    {39, 39, S::None, "endocanthion_r", "right eye, inner corner"},
    {40, 40, S::None, "lower_lid_r_inner", "right lower eyelid, inner"},
    {41, 41, S::None, "lower_lid_r_outer", "right lower eyelid, outer"},
    {42, 42, S::None, "endocanthion_l", "left eye, inner corner"},
    {43, 43, S::None, "upper_lid_l_inner", "left upper eyelid, inner"},
    {44, 44, S::None, "upper_lid_l_outer", "left upper eyelid, outer"},
    {45, 45, S::None, "exocanthion_l", "left eye, outer corner"},
    {46, 46, S::None, "lower_lid_l_outer", "left lower eyelid, outer"},
    {47, 47, S::None, "lower_lid_l_inner", "left lower eyelid, inner"},
    {48, 48, S::None, "cheilion_r", "right mouth corner"},
    {49, 49, S::None, "upper_lip_r_outer", "upper lip vermilion border, right"},
    {50, 50, S::None, "crista_philtri_r", "top of the right philtral column"},
    {51, 51, S::None, "labiale_superius", "upper lip, vermilion border at the midline"},
    {52, 52, S::None, "crista_philtri_l", "top of the left philtral column"},
    {53, 53, S::None, "upper_lip_l_outer", "upper lip vermilion border, left"},
    {54, 54, S::None, "cheilion_l", "left mouth corner"},
    {55, 55, S::None, "lower_lip_l_outer", "lower lip vermilion border, left"},
    {56, 56, S::None, "lower_lip_l_inner", "lower lip vermilion border, left of the midline"},
    {57, 57, S::None, "labiale_inferius", "lower lip, vermilion border at the midline"},
    {58, 58, S::None, "lower_lip_r_inner", "lower lip vermilion border, right of the midline"},
    {59, 59, S::None, "lower_lip_r_outer", "lower lip vermilion border, right"},
    {60, 60, S::None, "inner_lip_r_corner", "inner lip contour, right corner"},
    {61, 61, S::None, "inner_upper_lip_r", "inner upper lip, right"},
    {62, 62, S::None, "stomion_superius", "inner upper lip, midline"},
    {63, 63, S::None, "inner_upper_lip_l", "inner upper lip, left"},
    {64, 64, S::None, "inner_lip_l_corner", "inner lip contour, left corner"},
    {65, 65, S::None, "inner_lower_lip_l", "inner lower lip, left"},
    {66, 66, S::None, "stomion_inferius", "inner lower lip, midline"},
    {67, 67, S::None, "inner_lower_lip_r", "inner lower lip, right"},
    {68, 68, S::None, "hairline_centre", "hairline at the midline (trichion)"},
    {69, 69, S::None, "hairline_r", "hairline above the right eyebrow's outer half"},
    {70, 70, S::None, "hairline_l", "hairline above the left eyebrow's outer half"},
    {71, 71, S::Right, "earlobe_r", "lowest point of the right earlobe"},
    {72, 71, S::Left, "earlobe_l", "lowest point of the left earlobe"},
    {73, 72, S::Right, "malar_r", "right apple-cheek (malar) centre"},
    {74, 72, S::Left, "malar_l", "left apple-cheek (malar) centre"},
    {75, 73, S::None, "submental", "double-chin (submental) centre, under the chin"},
}};

constexpr bool tableIsOrdered() {
  for (int i = 0; i < kPointCount; ++i) {
    if (kTable[static_cast<std::size_t>(i)].index != i) return false;
  }
  return true;
}
static_assert(tableIsOrdered(), "the landmark table must be in index order");

}  // namespace

const std::array<PointInfo, kPointCount>& pointTable() { return kTable; }

const PointInfo& pointInfo(int index) {
  if (index < 0 || index >= kPointCount) {
    throw InvalidInputError("landmark index " + std::to_string(index) + " is outside 0.." +
                            std::to_string(kPointCount - 1));
  }
  return kTable[static_cast<std::size_t>(index)];
}

int pointIndex(std::string_view name) {
  for (const PointInfo& p : kTable) {
    if (p.name == name) return p.index;
  }
  throw InvalidInputError("unknown landmark name '" + std::string(name) + "'");
}

int pointIndexOfPaperId(int paperId, Side side) {
  for (const PointInfo& p : kTable) {
    if (p.paperId == paperId && p.side == side) return p.index;
  }
  throw InvalidInputError("no landmark with the paper's id " + std::to_string(paperId) +
                          (side == Side::Right  ? " on the right"
                           : side == Side::Left ? " on the left"
                                                : " without a side"));
}

}  // namespace facebooth::landmarks
