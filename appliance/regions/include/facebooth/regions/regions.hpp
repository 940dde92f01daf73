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
#include <vector>

namespace facebooth::regions {

// The scan prepared once for all region (and operator) work: the mesh in the face frame.
struct FaceContext {
  const Mesh* mesh = nullptr;        // the original scan, rig frame (not owned; must outlive the context)
  MatX3d V;                          // its vertices in the face frame (mm), same rows as mesh->V
  MatX3d N;                          // unit area-weighted vertex normals in the face frame (outward)
  landmarks::LandmarkSet landmarks;  // the scan's landmarks (rig frame + the face frame transform)
  std::vector<std::vector<int>> neighbours;  // 1-ring vertex neighbours (sorted)
  double iodMm = 0;                  // inter-ocular distance of this face (landmarks::interOcularDistance)
  double scale = 1;                  // iodMm / preset.referenceIodMm: every preset length is multiplied by it

  // Landmark `index` (points.hpp) in the face frame (mm). \throw InvalidInputError when it is not usable.
  Eigen::Vector3d point(int index) const;
  bool usable(int index) const;
  // A preset length (mm at the reference face) scaled to this face.
  double mm(double presetMm) const { return presetMm * scale; }
};

// \throw InvalidInputError when the landmark set has no face frame or the eyes (36..47) are not usable.
FaceContext makeFaceContext(const Mesh& mesh, const landmarks::LandmarkSet& set, const Preset& preset);

// One part's vertex sets. `cores` are keyed by sub-part ("" for a single core; "right"/"left" for bilateral parts;
// "I"/"II" for the nose bridge); cores are disjoint; `transition` excludes every core. All index lists are sorted,
// unique vertex indices of FaceContext::mesh. Each core and the transition are connected on the surface
// (the piece connected to the part's landmarks; stray vertices caught inside a box elsewhere are dropped).
struct Region {
  std::string part;                                 // the part name (partNames())
  std::map<std::string, std::vector<int>> cores;
  std::vector<int> transition;
  std::string unavailable;                          // non-empty: why the part cannot be edited on this scan
  std::vector<std::string> notes;                   // what was adapted (e.g. "tip band widened to 4.1 mm")
  bool available() const { return unavailable.empty(); }
  std::vector<int> allCore() const;                 // union of the cores, sorted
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
