// Region selection of the paper's section 3: for every editable part, the DEFORMATION (core) vertices its operator
// moves and the TRANSITION vertices the Laplacian deformation carries; every other vertex stays fixed.
// All selection happens in the face frame (landmarks/landmark_set.hpp), with the paper's millimetre constants taken
// from a Preset and scaled with the face (FaceContext::scale).
#pragma once

#include "facebooth/core/mesh.hpp"
#include "facebooth/landmarks/landmark_set.hpp"
#include "facebooth/regions/preset.hpp"

#include <Eigen/Core>

#include <map>
#include <string>
#include <string_view>
#include <limits>
#include <vector>

namespace facebooth::regions {

// The scan prepared once for all region (and operator) work: the mesh in the face frame.
struct FaceContext {
  const Mesh* mesh = nullptr;                // the original scan, rig frame (not owned; must outlive the context)
  MatX3d V;                                  // its vertices in the face frame (mm), same rows as mesh->V
  MatX3d N;                                  // unit area-weighted vertex normals in the face frame (outward)
  landmarks::LandmarkSet landmarks;          // the scan's landmarks (rig frame + the face frame transform)
  std::vector<std::vector<int>> neighbours;  // 1-ring vertex neighbours (sorted)
  std::vector<char> onBoundary;              // 1 for a vertex on an open edge (an edge of one triangle only)
  double iodMm = 0;                          // inter-ocular distance of this face (landmarks::interOcularDistance)
  double scale = 1;                          // iodMm / preset.referenceIodMm: every preset length is multiplied by it
  double minConfidence = 0;                  // the preset's general.min_confidence: usable() needs at least this

  // Landmark `index` (points.hpp) in the face frame (mm). \throw InvalidInputError when it is not usable.
  Eigen::Vector3d point(int index) const;
  bool usable(int index) const;  // Landmark::usable() and confidence >= minConfidence
  // A preset length (mm at the reference face) scaled to this face.
  double mm(double presetMm) const { return presetMm * scale; }
};

// Edge-path distances (Dijkstra over the 1-ring graph, edge lengths in mm). `dist` has one entry per vertex: the
// seeds hold their start distance (0, or more), every other vertex infinity; on return each vertex holds its
// distance. The paths pass only through vertices where `within` is 1 (null: everywhere) and stop short of maxMm
// (farther vertices stay infinite).
void edgePathDistances(const FaceContext& face, std::vector<double>& dist, const std::vector<char>* within = nullptr,
                       double maxMm = std::numeric_limits<double>::infinity());

// \throw InvalidInputError when the landmark set has no face frame or the eyes (36..47) are not usable.
FaceContext makeFaceContext(const Mesh& mesh, const landmarks::LandmarkSet& set, const Preset& preset);

// A line across the mouth in the face frame: y linear in x between its nodes (x ascending), flat beyond the ends.
struct LipLine {
  std::vector<Eigen::Vector2d> nodes;
  double at(double x) const;
};
// The mouth's three lines through the usable lip landmarks (face frame): the upper lip's vermilion-skin border
// (48, 49-53, 54), the contact line where the lips meet (48, 60, then the means of the inner points facing each
// other 61|67, 62|66, 63|65, then 64, 54: on a closed mouth each pair lies on the same crease, and either point alone
// is off it by the landmarks' noise) and the lower lip's border (48, 59-55, 54). The lips' fullness profile follows
// these lines rather than the heights of 51, 62 and 57 (the lips curve; the region keeps the paper's boxes:
// appliance/edit/README.md). \throw InvalidInputError when 48, 54, 51, 57 or both of 62 and 66 are not usable.
struct LipLines {
  LipLine upperBorder, contact, lowerBorder;
};
LipLines lipLines(const FaceContext& face);

// One part's vertex sets. `cores` are keyed by sub-part ("" for a single core; "right"/"left" for bilateral parts;
// "I"/"II" for the nose bridge); cores are disjoint; `transition` excludes every core. All index lists are sorted,
// unique vertex indices of FaceContext::mesh. Each core and the transition are connected on the surface
// (the piece connected to the part's landmarks; stray vertices caught inside a box elsewhere are dropped). Precisely:
// every connected piece of a core holds a seed vertex (the vertex of the box nearest the part's landmark), so a
// bilateral part has one piece per side and the forehead's "horizontal" core is its two arms either side of the
// crossing (which belongs to "vertical"); every connected piece of the transition borders a core (one ring per side
// for bilateral parts). No core vertex has a neighbour outside the cores and the transition (README: the ring).
struct Region {
  std::string part;  // the part name (partNames())
  std::map<std::string, std::vector<int>> cores;
  std::vector<int> transition;
  // Per-vertex operator weights, aligned with cores[name] (same length and order): 1 deep inside the core, falling
  // smoothly to 0 toward its border: w = 3t^2 - 2t^3 with t = d / d_max, d the surface (edge-path) distance from the
  // transition vertices bordering the core (a core vertex on the border has d = one edge, w > 0), d_max the largest d
  // in that core. An operator may scale its displacement by w (the widened nose tip and alae are meant to: their
  // bands are wider than the paper's, README); the paper's operators move the whole core (w ignored).
  std::map<std::string, std::vector<double>> weights;
  // Shape values of the selection that an operator needs (face frame, mm), by name. The forehead: "vertical_bar_x"
  // (the vertical bar's centre line, x of point 27) and "vertical_bar_half_width" (the bar proper; its "vertical"
  // core also holds the fillets that round the cross's inner corners). Empty for the other parts.
  std::map<std::string, double> geometry;
  std::string unavailable;         // non-empty: why the part cannot be edited on this scan
  std::vector<std::string> notes;  // what was adapted (e.g. "tip band widened to 4.1 mm")
  bool available() const { return unavailable.empty(); }
  std::vector<int> allCore() const;  // union of the cores, sorted
};

// The parts, in the paper's order: eyes, nose_bridge, nose_tip, alae, upper_lip, lower_lip, forehead, masseter,
// apple_cheeks, chin, double_chin.
const std::vector<std::string>& partNames();

// Slider values that change a part's geometry (not only its displacement), by slider name: the apple cheeks'
// "radius" (mm) and the eyes' "size" (mm; the paper's transition widens with p, eq. 3.2). Others ignore them.
using GeometrySliders = std::map<std::string, double>;

// Selects one part. A missing or low-confidence landmark the part needs, or a part that comes out empty, gives a
// Region with `unavailable` set (never an exception). \throw InvalidInputError for an unknown part name.
Region selectRegion(std::string_view part, const FaceContext& face, const Preset& preset,
                    const GeometrySliders& sliders = {});

}  // namespace facebooth::regions
