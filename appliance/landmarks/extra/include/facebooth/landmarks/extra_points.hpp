// The paper's extra points 68-73 (hairline, earlobes, apple cheeks, submental) estimated from a scan's geometry and
// colour, given the 68 detected points and the face frame.
#pragma once

#include "facebooth/core/mesh.hpp"
#include "facebooth/landmarks/landmark_set.hpp"

namespace facebooth::measure {
class ClosestPointQuery;
}
namespace facebooth::calib {
struct Rig;
}

namespace facebooth::landmarks {

// Every length is in units of the face's inter-ocular distance d: the distance (mm) between the two eye centres,
// the means of points 36-41 and 42-47 (≈ 60-65 mm for adults), so that one set of defaults fits any face size.
// Angles in degrees. All directions are those of the face frame (landmark_set.hpp: x subject's right -> left,
// y up, z out of the face).
struct ExtraPointParams {
  double profileStep = 0.02;       // d, sampling step of the surface profiles and height maps (> 0, ≤ 0.1)
  // Hairline (68-70).
  double skinThreshold = 5.0;      // robust distance (chromaticity r,g and log brightness, each in units of this
                                   // face's skin spread) above which a surface sample is "not skin" (> 0)
  double hairRun = 0.12;           // d, surface length above the boundary that must be mostly not skin (> 0)
  double hairFraction = 0.7;       // fraction of that run (and of the same length below: skin) needed, 0.5..1
  double hairSearchStart = 0.12;   // d of surface above the brow point before the search starts (skips the brow)
  double hairPatchHalfWidth = 0.1;  // d: a candidate is a strand of hair on the forehead, not the hairline, when the
                                    // profiles ½ and 1 of this to either side of it see mostly skin over the run
                                    // above it, on both sides (0 = no strand test) (0..0.5)
  double hairPatchFraction = 0.5;   // "mostly skin": less than this fraction of one side's known samples not skin
                                    // (0..1)
  double minColourViewCos = 0.35;  // a sample's colour counts (skin or not) only where the surface faces the centre
                                   // camera (the rig origin) at least this squarely (cos of the view angle; 0.35 ≈
                                   // 70°): toward the crown the texture is seen grazing and its colour, shading-
                                   // corrected by a cosine near 0, says little (on Lee's bald head it "found" hair
                                   // on one noise seed of five, 24 mm above the others) (0..1)
  double foreheadTurnDeg = 55.0;   // the forehead ends where the surface normal rises this far above the face's
                                   // forward direction (the curvature cue: hairline search never looks past the
                                   // crown, and the no-hair fallback never lies above this turn) (10..89)
  // Earlobes (71).
  double earJump = 0.08;           // d, a lateral step of the side-view surface at least this big, going down, is
                                   // the free lower edge of the lobe (> 0)
  double earMinLength = 0.15;      // d, ... and that edge runs at least this far front to back (an adult's lobe
                                   // ~15-20 mm; Lee's and the ICT head's 22 mm), else no lobe is found (0..1)
  double earBackdrop = 0.45;       // d, ... with surface (the neck, the jaw) within this far below it, seen from the
                                   // side: a scan's own lower border has none (0..1]. 0.3 until session 21: Lee's
                                   // neck lies 0.27-0.30 d below his left lobe, which was lost on one seed of five
                                   // when the landmarks moved the map by a fraction of a row (with 49 dlib boxes)
  // Apple cheeks (72).
  double malarSmoothing = 0.04;    // d, Gaussian sigma applied to the prominence map before its maximum is taken
  // The apex is the maximum of the smoothed prominence less a quadratic pull towards where the apple lies on a
  // typical face: below the eye centre moved malarPriorLateral of the way to the outer canthus, malarPriorDepth of
  // the way down from the lower lid to the alar base; the pull costs malarPriorPull d of prominence at
  // malarPriorRadius d from there. On a smooth cheek without a distinct mound the prominence's maximum otherwise
  // drifts to the search region's border (the ICT scan: beside the mouth corner and at the outer canthus; with a
  // pull-free zone of 0.05-0.15 d around the place, to the region's medial edge); a mound's apex moves little (a
  // 3 mm wide bump's by < 0.5 mm; Lee's, 0.6 mm).
  double malarPriorLateral = 0.2;  // -1..1
  double malarPriorDepth = 0.7;    // 0..1
  double malarPriorRadius = 0.2;   // d, > 0
  double malarPriorPull = 0.01;    // d, >= 0
  // The point is the centroid of the score's top: the cells joined to the maximum whose score lies within
  // malarPlateau d of it (a tenth of the 0.04 d prominence that counts as a distinct mound), each weighted by how
  // far above that level it lies. On a smooth cheek the top is a plateau several mm wide whose highest cell the
  // scan's noise moves about (the ICT head's left cheek: 0.78 mm SD over noise seeds); its centroid moves less. A
  // distinct mound's top is its apex (0 = the highest cell, sub-cell refined; 0..0.05).
  double malarPlateau = 0.004;
  // Confidence given to a point placed from facial proportions only (0..1).
  double proportionConfidence = 0.25;
};

// Fills set[pt::kHairlineCentre .. pt::kSubmental] (indices 68..75) with Source::Estimated, a confidence in 0..1
// and flags; points whose source is Source::Manual are left as they are (an operator's override wins). Every
// point lies on the mesh (a ray hit or a closest point), but for an earlobe from proportions where the scan has no
// surface (flag "off-scan"). Methods (README "Extra points"):
//  - hairline 68 (midline), 69 (right, above brow point 19), 70 (left, above 24): a surface profile walked up
//    from the brows in a vertical plane (ray casts from inside the head, so the profile follows the forehead's
//    curvature over the crown); each sample's colour is compared with skin statistics learned on this face's
//    cheeks and lower forehead (chromaticity and shading-compensated log brightness, robust median/MAD); the first
//    sample above which the surface stays mostly non-skin is the hairline, unless the parallel profiles on both
//    sides see skin there (a strand of hair on the forehead). Flag "texture-boundary". A forehead whose
//    surface simply ends above skin at a plausible height (0.6..1.4 middle thirds: dark hair gives the scanner too
//    little contrast to measure) ends at the hairline: flag "scan-edge", confidence 0.45 — unless the rig is given
//    and the surface just beyond the edge lies outside the booth's field of view (flag "field-of-view"). No boundary
//    before the forehead turns into the scalp (bald, hair cap, shaved), no colour, or the scan cut off: the upper
//    facial third equal to the middle one (brow line to subnasale), capped by the forehead turn, at
//    params.proportionConfidence or less; flags "no-hair-found", "no-colour", "profile-truncated", "proportions".
//  - earlobes 71 (right, left): a side-view height map of the region lateral to and behind jaw point 0/16; the
//    lowest place where the surface steps medially by params.earJump or more going down (the lobe's free edge,
//    with the neck behind it), supported by neighbouring columns, 0.4..2.2 d behind the outer eye corner, 0.5..1.8 d
//    below the eye centre, ≥ 0.3 d lateral to the corner; the lobe's lower outline walked from there to the front
//    and back and found between the map's rows and columns, at least params.earMinLength long; the point at its
//    lowest height, at the outline's depth centroid weighted towards its lowest part, on the lobe's surface just
//    above it (continuous in the scan and in where the map's samples fall). Flag "lobe-edge". Not found:
//    proportions (at the height of
//    subnasale 33, else 1.1 d below the eye centre; 1.3 d behind the outer corner, 0.5 d lateral to it; onto the
//    surface seen from the side there),
//    flags "ear-not-found", "proportions"; with no surface there the point stays at that place, flag "off-scan".
//  - apple cheeks 72 (right, left): the maximum of the cheek's prominence (height along +z above the plane through
//    the region's border, smoothed) in the cheek polygon lower lid 40, 41 and outer eye corner 36 (all 0.15 d
//    lower), mouth corner 48, alar base 31 (0.15 d lateral) — 47, 46, 45, 54, 35 on the left: the paper's malar
//    transition region without the nose's side wall below the inner eye corner. Flag "prominence"; a maximum on
//    the region's border is flagged "region-edge" with a lower confidence; no region (implausible points) or a cheek
//    mostly not scanned: midway between alar base and eye corner, flags "region-empty"/"cheek-not-scanned",
//    "proportions".
//  - submental 73: a midline profile of the under-chin surface seen from a point in the air below and in front of
//    menton 8; the point halfway (along the surface) between the chin turning under (normal more down than
//    forward) and the neck (normal more forward than down). Flags "under-chin-profile", else "profile-truncated"
//    or "proportions" (0.35 d behind and 0.1 d below menton, onto the midline profile, else the closest point).
// mesh: rig frame (mm), textured (TC/FTC + texture) or vertex-coloured; geometry alone still gives every point
// (the hairline then from proportions). set: set.hasFrame; the detected points each estimate is built from:
// the eyes 36-47 (the scale d: all eight points), brows 21, 22 and subnasale 33 (hairline; 19 / 24 for its sides),
// jaw point 0 / 16 (earlobes), the cheek corners above (malar), menton 8 (submental), a midline point (hairline
// centre, submental). Degrades PER POINT: an estimate whose input point is not usable, or that fails inside, is
// Source::Missing (confidence 0, flags "not-found" and "needs-<name>" or "estimation-failed") and the others are
// still estimated; any missing extra point adds the warning "extra-points-missing" naming them.
// \throw InvalidInputError when set has no frame, the points give no plausible inter-ocular distance (wrong units),
// params are out of range, or the tree is not the mesh's.
// Cost: ~20k ray casts, a few ms to tens of ms after the tree is built.
void estimateExtraPoints(const Mesh& mesh, LandmarkSet& set, const ExtraPointParams& params = {});

// The same with a prebuilt tree of `mesh` (e.g. the one the lifting used); tree must have been built from mesh.
// rig (optional): the booth that scanned it. A forehead whose surface ends where it leaves the projector's field of
// view or every camera's is cut by the frame, not by the hair: no "scan-edge" hairline there (flag "field-of-view",
// the proportional fallback instead). Without a rig that cannot be told.
void estimateExtraPoints(const Mesh& mesh, const measure::ClosestPointQuery& tree, LandmarkSet& set,
                         const ExtraPointParams& params = {}, const calib::Rig* rig = nullptr);

// The inter-ocular distance d (mm) of a set: |mean(36..41) - mean(42..47)|.
// \throw InvalidInputError when one of 36..47 is not usable.
double interOcularDistance(const LandmarkSet& set);

}  // namespace facebooth::landmarks
