// Lifting 2D detections onto the mesh: each point's camera ray -> first hit on the surface, checked for
// visibility in each view, combined over the views into one 3D point with a confidence, the views and flags.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/landmarks/detector.hpp"
#include "facebooth/landmarks/landmark_set.hpp"
#include "facebooth/measure/closest_point.hpp"

#include <string>
#include <vector>

namespace facebooth::landmarks {

// One view's detection: the camera (a name of rig.cameras) and the face found in that camera's image.
struct ViewDetection {
  std::string camera;
  FaceDetection2D face;
  bool primary = false;  // the view the face was detected in (others got their box projected from it); at most one
};

struct LiftParams {
  double maxViewAngleDeg = 72.0;  // degrees: a hit whose surface normal is farther than this from the direction
                                  // to the camera is not trusted in that view (grazing / back-facing)
  double visibilityTolMm = 2.0;   // mm: a side view uses a point only if its own ray and the re-cast of the
                                  // primary view's hit from that camera land within this of each other
  double outlierMm = 3.0;         // mm: a view farther than this from the robust combination is dropped (flag
                                  // "views-disagree", warning)
  double silhouetteStepPx = 3.0;  // px: neighbour rays this far apart whose hits differ by more than
  double silhouetteJumpMm = 8.0;  // mm: this are a depth edge (flag "silhouette", lower confidence)
  double nearMissMm = 1.5;        // mm: a primary ray that misses the surface but passes this close to it (within
                                  // holeFitDepthMm of the neighbouring points' depth) takes the closest surface
                                  // point (flag "near-miss"), blended towards the hole fit as the ray passes
                                  // farther: all near miss where it touches, all hole fit at this; 0 = off
  double nearMissBehindMm = 2.0;  // mm: ... and only where that surface lies behind the hole fit's plane: none at
                                  // the plane, fully from this depth behind it (a smoothstep) (> 0)
  double innerLipTouchMm = 0.4;   // mm: ... and for the inner lip points 60..67 only where the ray passes within
                                  // this of that surface (all at 0, none from this distance: behind the mouth's
                                  // opening lies the mouth's inside, which they never mark) (> 0)
  double holeFitRadiusMm = 5.0;   // mm: the local surface fit of a ray on a hole uses vertices this close to it
  double holeFitDepthMm = 25.0;   // mm: ... and this close in depth to the neighbouring landmarks' hits
  double holeFitNearMm = 3.0;     // mm: a hole fit this close to the scan's surface (across an eye's, a nostril's
                                  // or the mouth's opening) keeps confidence 0.4; farther it falls smoothly to 0.2
  double holeFitFarMm = 10.0;     // mm: ... at this distance and beyond (past the scan's edge, where the plane only
                                  // extends the surface it saw: 16-30 mm off on the unlit jaw); from half-way
                                  // (flag "beyond-scan", warning) (> holeFitNearMm)
  double contourBehindMm = 25.0;  // mm: a jaw-contour ray whose hit lies this far behind the nearby inner points'
                                  // (or that meets nothing) takes the occluding-contour point (flag "contour")
  double contourGrazingBehindMm = 15.0;  // mm: ... and so does one that only grazes a surface this far behind them
                                         // (the neck seen past the jaw's outline: Lee's point 7 on one seed of
                                         // five, 21 mm behind, 8 mm behind the other seeds' contour point)
  double contourBlendMm = 5.0;    // mm: ... gradually: a hit within this of those depths is blended with the contour
                                  // point (a smoothstep from none at depth - this to all at depth + this), so the point
                                  // does not jump when the nearby points' depth moves; 0 = a hard switch
  bool holeFallback = true;       // false: a point no view hits is Missing (no surface fit; a quick first pass)
};

// Lifts the 68 points of every view onto the mesh (rig frame, mm) and combines them. Per point:
//  1. per view: ray = calib::pixelRay(camera, pixel) -> tree.firstHit; a miss or a back-facing hit (a hole lets
//     the ray through to the inside of the head) is "no hit" in that view, a hit more than maxViewAngleDeg from
//     the ray's reverse is "grazing" (see 3);
//  2. non-primary views: used only where the point is visible there: the primary view's hit re-cast from that
//     camera reaches it first (within visibilityTolMm: nothing occludes it) and the surface there faces that
//     camera (within maxViewAngleDeg); never where the primary ray falls on a hole (its near miss or hole fit
//     stands alone: the other views' hits lie on the hole's rim);
//  3. combination: weights w = cos²(view angle) (the angle between the surface normal and the direction to the
//     camera); a robust centre (the weighted geometric median of ≥ 3 views, the primary's hit of 2); the mean with
//     weights w·exp(-½(d/σ)²), d = distance to that centre, σ = outlierMm/3 (continuous: a slightly different mesh
//     moves the point slightly), snapped onto the surface (closest point); views beyond outlierMm are not listed
//     (flag "views-disagree"). Only grazing hits (beyond maxViewAngleDeg but front-facing: a silhouette) in every
//     view: the primary's (else the squarest) is used, flag "grazing", confidence ≤ 0.3;
//  4. no view hits (a hole in the mesh under every ray): a plane fitted to the mesh vertices within holeFitRadiusMm
//     of the primary ray (and within holeFitDepthMm of the neighbouring points' depth; twice or four times that
//     radius where fewer than 8 are that close, a disc of 8-32 blended into the next one's plane, so the point
//     does not jump when a noise seed's rim has a few vertices fewer within the disc) is intersected with the ray
//     (source Estimated, flag "hole-fallback", confidence ≤ 0.4, and less by the fit's distance from the scan's
//     surface: holeFitNearMm/holeFitFarMm, flag "beyond-scan"); none either -> Source::Missing, flag
//     "not-found". A point whose primary-view ray missed (or grazed) the surface but was found in another view gets
//     flag "missed-in-<camera>". The jaw contour 0..16 (a silhouette: each view sees a different 3D point) uses the
//     primary view alone, never another view's hit (another 3D point): a primary ray on a hole takes the hole fit
//     (4.); so do the mouth's corners 48 and 54 (where the lips' outline ends in each picture: another view's corner
//     is another 3D point) with the primary's near miss and hole fit of 3.; where a jaw point's primary ray meets
//     nothing or lands more than contourBehindMm behind the nearby inner points (the ear or neck past the cheek; a
//     grazing hit: contourGrazingBehindMm), the point is the first surface point along the ray within 4 mm of it (the
//     occluding contour; flag "contour", confidence 0.4). A hit within contourBlendMm of those depths is blended
//     with that point (a smoothstep), so the point does not jump when the nearby points' depth moves;
//  5. a jaw-contour point still Missing after 4. (its primary ray passes the scan's edge too far for a contour point
//     or a hole fit) goes on that ray at the depth of its nearest placed contour neighbours, interpolated by index
//     (source Estimated, flag "jaw-interpolated", confidence 0.2). Not with holeFallback false.
// Confidence (0..1): 0.9 for a point seen by ≥ 2 agreeing views, 0.75 for one view, times 0.6 for a depth edge
// ("silhouette") and 0.7 for the jaw contour 0..16 (a silhouette point by nature in 2D); views = the cameras
// used. Returns a LandmarkSet with points 0..67 filled (68.. Missing, no frame) and warnings ("point-on-hole",
// "jaw-interpolated", "points-missing", and "views-disagree" when more than half of the inner points 17..67 dropped a
// view: some disagreement is normal, dlib places brows and closed lids a few mm apart in views 35° apart).
//
// \throw InvalidInputError when detections is empty, names an unknown camera, has no or two primary views, or a
// pixel is not finite.
LandmarkSet liftDetections(const measure::ClosestPointQuery& tree, const calib::Rig& rig,
                           const std::vector<ViewDetection>& detections, const LiftParams& params = {});

// One ray onto the mesh with the hole fallback of liftDetections step 4 (used by manual overrides from a screen
// ray too): a direct hit facing the ray within maxViewAngleDeg -> source Detected, confidence 1, no flags; the local
// plane fit -> Estimated, confidence 0.4 falling to 0.2 as the fit lies farther from the surface (holeFitNearMm to
// holeFitFarMm; flag "beyond-scan" from half-way), flag "hole-fallback"; neither -> Missing (confidence 0, flag
// "not-found"). views stay empty (the caller names them). depthHintMm: the expected ray
// parameter t (mm along the unit direction, e.g. from neighbouring points), or NaN for none.
Landmark castOntoMesh(const measure::ClosestPointQuery& tree, const calib::Ray& ray, double depthHintMm,
                      const LiftParams& params = {});

}  // namespace facebooth::landmarks
