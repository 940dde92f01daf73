// Anthropometry of a scanned face: the table of distances, angles, ratios and the symmetry index computed from the 3D
// landmarks and the surface, the same way before and after an edit; and how landmarks follow an edited surface.
#pragma once

#include "facebooth/core/mesh.hpp"
#include "facebooth/landmarks/landmark_set.hpp"

#include <Eigen/Core>

#include <limits>
#include <string>
#include <vector>

namespace facebooth::measure {

// One row of the table. Every definition is in the FACE FRAME of the landmark set (landmark_set.hpp: x from the
// subject's right to left, y up, z out of the face, mid-sagittal plane x = 0, origin at the nasion); the full table
// (definitions, references) is in appliance/measure/README.md and in anthropometryTable().
struct Measurement {
  std::string name;        // snake_case, stable (the report and the JSON key on it), e.g. "intercanthal_width"
  std::string unit;        // "mm", "deg" or "ratio"
  double value = std::numeric_limits<double>::quiet_NaN();        // NaN when !valid
  std::string definition;  // one line: which points, straight or along the surface, which plane
  std::string reference;   // the literature source of the measure (and its norm where the source gives one)
  double uncertainty = std::numeric_limits<double>::quiet_NaN();  // 1 SD in `unit`; NaN until measured (see
                                                                  // measurementSpread)
  // 1 SD in `unit` from THIS scan's landmark confidences (measureFace with MeasureOptions::landmarkUncertainty):
  // first-order propagation of each point's positional SD σ_j (landmarkSdMm) through the row, by central differences
  // of the row's own computation over the points' three face-frame coordinates. NaN for an invalid row and for the
  // symmetry rows (they depend on the mirror plane fitted to many points, not on a point's place). The booth's
  // repeatability (`uncertainty`, from repeated scans) already holds the ordinary detection noise; this term says
  // how much less certain the row is on this scan because of points found the weak way (one view, a hole fallback,
  // a grazing ray).
  double landmarkUncertainty = std::numeric_limits<double>::quiet_NaN();
  std::vector<int> points; // landmark indices (points.hpp) the value depends on
  bool valid = false;
  std::string reason;      // why not valid (a missing landmark named, a surface search that found nothing); "" if valid
};

struct MeasureOptions {
  double profileStepMm = 0.25;      // sampling step of the surface profiles (midline, alar level), mm
  double symmetryMaxMm = 10.0;      // symmetry: a mirrored vertex farther than this from the surface is not compared
                                    // (the other side is missing there: a hole, not asymmetry), mm
  double frontalMinNormalZ = 0.2;   // symmetry: a vertex counts as frontal when its face-frame normal has z > this
  bool surfaceDistances = true;     // also the along-surface (geodesic.hpp) distances; false = straight lines only
  double bridgeGapMm = 6.0;         // the along-surface distances jump holes of the scan up to this size straight
                                    // (SurfacePathOptions::bridgeGapMm; the inner canthi and mouth corners are often
                                    // holes in a booth scan), mm
  double tapeStepMm = 2.0;          // the along-surface distances' SurfacePathOptions::tapeStepMm (mm; 0 = the exact
                                    // polyline): bridges scan noise, costs < 0.2 % on the nose bridge's ~5 mm radius
  bool landmarkUncertainty = true;  // fill Measurement::landmarkUncertainty (6 evaluations of a row per point)
  double landmarkSdPerConfidenceMm = 0.5;  // landmarkSdMm's scale
};

// A landmark's positional SD (mm, per axis) from its confidence c: scale × (1/c − 1): 0 for a manual or certain point
// (c = 1); with the default 0.5 mm, 0.06 mm for a point seen by two agreeing views (0.9), 0.17 mm from one view
// (0.75), 0.75 mm for a hole fallback (0.4), 1.2 mm for a grazing ray (0.3); infinite for an unusable point (c = 0).
// The scale is fitted to the lifting errors of fran360's five noise seeds (the reconstructed scan's points against
// the same detections lifted onto the true mesh, 340 points of 0-67): it matches their per-axis RMS over the points
// within 5 mm (0.52 mm), and 84 % of the per-axis errors lie within 1 SD; the jaw contour's few gross misses (a 2D
// silhouette point landing on another surface, up to 48 mm) stay outside any such model (README, "Uncertainty").
double landmarkSdMm(double confidence, double scaleMm = 0.5);

// The table for a face: the measurements in a fixed order (anthropometryTable()'s), each valid or with a reason.
// The mesh is in the frame of the landmarks' rigMm (the rig frame of a scan; the mesh's own frame for a fixture).
// \throw InvalidInputError when the set has no face frame (hasFrame false) or the mesh has no triangles / fails
// facebooth::validate. Missing landmarks or a surface that lacks a part never throw: those rows are invalid with
// the reason. Cost: one copy of the mesh in the face frame and its AABB tree (O(F log F)), the profile ray casts,
// and one ray cast + closest point per frontal vertex for the symmetry: 0.1-0.25 s for the 26,719-vertex ICT head.
std::vector<Measurement> measureFace(const Mesh& mesh, const landmarks::LandmarkSet& set,
                                     const MeasureOptions& options = {});

// The rows measureFace returns, with name, unit, definition, reference and points filled and no value (for the
// README table and the report's legend).
std::vector<Measurement> anthropometryTable();

// The landmarks carried by an edit: every usable landmark moves by the displacement of its closest point on the
// original surface, p1 = p0 + Σ_k b_k (editedV[F(f,k)] - original.V[F(f,k)]) with (f, b) the closest point of p0
// on the original (barycentric); exact (p1 == p0 bit for bit) where the three corners did not move. The face frame
// is kept (the original's), so before and after are measured in one frame; source, confidence, views and flags
// are kept; missing points stay missing. A point flagged "off-scan" (an earlobe from proportions where the scan has
// no surface) stays where it is: the edit moves the scanned surface, not what the scan did not reach. \throw
// InvalidInputError when editedV has not original.V's shape or is not finite, or the mesh has no triangles.
landmarks::LandmarkSet moveLandmarks(const landmarks::LandmarkSet& set, const Mesh& original, const MatX3d& editedV);

// The angle at `vertex` between the rays to a and to b, in degrees (0..180). \throw InvalidInputError when a or b
// coincides with the vertex.
double angleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& vertex, const Eigen::Vector3d& b);
// The same angle with the three points projected onto the face frame's mid-sagittal (y, z) plane (x dropped): the
// profile angle of the nasofrontal and nasolabial definitions.
double sagittalAngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& vertex, const Eigen::Vector3d& b);
// The angle in degrees (0..180) between two directions (need not be unit). \throw InvalidInputError for a zero one.
double angleBetweenDeg(const Eigen::Vector3d& u, const Eigen::Vector3d& v);

// The spread of each measurement over repeated scans of one face (e.g. the simulated booth with several noise
// seeds): scans[s] is measureFace of scan s (same table order). Returns the first scan's rows with value = the mean
// and uncertainty = the sample SD (n - 1) over the scans where the row is valid (landmarkUncertainty NaN: it belongs
// to one scan); a row valid in fewer than 2 scans is invalid with the reason. \throw InvalidInputError when fewer than 2 scans are given or the tables differ in
// names/order.
std::vector<Measurement> measurementSpread(const std::vector<std::vector<Measurement>>& scans);

}  // namespace facebooth::measure
