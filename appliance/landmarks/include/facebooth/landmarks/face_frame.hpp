// Fitting the face frame (landmark_set.hpp's FaceFrame) to a scan's landmarks, and which points it depends on.
#pragma once

#include "facebooth/landmarks/landmark_set.hpp"

#include <string>
#include <vector>

namespace facebooth::landmarks {

struct FaceFrameParams {
  double pairOutlierMm = 4.0;  // mm: a mirrored pair whose midpoint lies farther than this from the plane (after
                               // the first fit) is dropped from the refit (an asymmetric or mislocated point)
};

struct FaceFrameReport {
  int pairsUsed = 0;              // mirrored point pairs in the final plane fit
  int midlineUsed = 0;            // midline points in the final plane fit
  double planeRmsMm = 0;          // RMS distance of the used pair midpoints / midline points to the plane (mm)
  double mirrorRmsMm = 0;         // RMS |mirror(p_right) - p_left| over the used pairs (mm): the face's asymmetry
  std::vector<int> droppedPairs;  // right-side index of each pair dropped as an outlier
  std::string upFrom;             // "nasion-subnasale" or "eyes-mouth" (the fallback)
};

// THE FACE FRAME FIT (the definition of FaceFrame; mm, right-handed):
//  * mid-sagittal plane: the plane that best maps the mirrored iBUG pairs (brows 17-26, eyes 36-47, nose 31-35,
//    mouth 48-67; not the jaw contour 0-16, a silhouette in 2D) onto each other and contains the midline points
//    (27-30, 33, 51, 57, 62, 66): its normal n = the dominant direction of the pair differences p_left - p_right
//    (largest eigenvector of their weighted scatter), its offset = the weighted mean of n·midpoint over pairs and
//    n·p over midline points; refitted once without the pairs whose midpoint is beyond pairOutlierMm. Exact for a
//    mirror-symmetric set of points.
//  * x axis = n, oriented from the subject's right to the subject's left (the "_l" points have larger x);
//  * y axis (up) = nasion (27) - subnasale (33), with its x component removed, normalised (the nose line of the
//    upper face; fallback when either is unusable: eye-corner midpoint - mouth-corner midpoint, upFrom says which);
//  * z axis = x × y: out of the face, toward the centre camera when the subject faces it;
//  * ORIGIN = the nasion (27) projected onto the mid-sagittal plane: x = 0 on the midline, y = 0 at the nasion's
//    height, z = 0 at the nasion's depth (points of the face have z < ~30 mm: the nose tip is at z ≈ +20..30);
//    fallback when the nasion is unusable: the inner eye corners' (39, 42) midpoint, projected the same way.
// Points with usable() false, and weight = confidence, are used; extra points 68..75 never are.
// \throw InvalidInputError when fewer than 4 mirrored pairs or neither up-vector pair is usable, or the points
// are degenerate (all pairs coincident).
FaceFrame fitFaceFrame(const LandmarkSet& set, const FaceFrameParams& params = {}, FaceFrameReport* report = nullptr);

// Fits the frame and stores it in set.frame (hasFrame = true).
void refitFaceFrame(LandmarkSet& set, const FaceFrameParams& params = {});

// True when fitFaceFrame uses the point at index (the iBUG points except the jaw contour); changing such a point
// moves the frame.
bool faceFrameDependsOn(int index);

// The index of the point's mirror partner (iBUG 68 pairs and the bilateral extras); the index itself for a midline
// point. \throw InvalidInputError for an index outside 0..kPointCount-1.
int mirrorIndex(int index);

}  // namespace facebooth::landmarks
