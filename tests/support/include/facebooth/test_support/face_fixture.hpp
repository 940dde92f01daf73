// Test fixtures: a real face (the ICT FaceKit neutral head) with its landmarks and face frame, and its mirror image,
// for the unit tests of the region and edit modules (no dlib, no rendering; cached per process).
#pragma once

#include "facebooth/core/mesh.hpp"
#include "facebooth/landmarks/landmark_set.hpp"

namespace facebooth::test_support {

struct FaceFixture {
  Mesh mesh;                         // mm; the mesh's own frame plays the rig frame
  landmarks::LandmarkSet landmarks;  // all 76 points usable, hasFrame = true
};

// The ICT FaceKit generic neutral head (FACEBOOTH_DATA_DIR/scans/ict_facekit_neutral/generic_neutral_mesh.obj, read
// in centimetres -> mm; 26,719 vertices: face, head, and the separate eye, mouth and eyelash parts the kit ships)
// with its 68 iBUG landmarks at the vertices landmark_vertex_indices.txt names (source Detected, confidence 1), the
// face frame fitted (landmarks::refitFaceFrame) and the extra points 68..75 estimated (landmarks::estimateExtraPoints;
// the mesh has no colour, so the hairline comes from proportions). Built once per process (thread-safe), returned
// by value (a copy the test may change). \throw FileError when the data files are missing or malformed.
FaceFixture ictFace();

// The mirror image of `face` across its face frame's mid-sagittal plane: every vertex p -> toRig(D·toFace(p)) with
// D = diag(-1, 1, 1) (x -> -x in the face frame), triangles (and UV triangles) reversed so they stay
// counter-clockwise seen from outside, normals mirrored, colours/UVs/texture kept; every landmark i takes the
// mirrored position, source, confidence, views and flags of landmarks::mirrorIndex(i) (the iBUG mirror permutation
// 0<->16 ... 17<->26, 31<->35, 36<->45, 39<->42, 48<->54, 60<->64, ...; extras 69<->70, 71<->72, 73<->74); the frame
// is kept (a mirror-symmetric fit maps onto itself: the mirrored set's own fit gives the same frame up to rounding).
// So a right-side region of `face` corresponds vertex for vertex to the left-side region of mirrored(face).
// \throw InvalidInputError when face.landmarks has no frame.
FaceFixture mirrored(const FaceFixture& face);

}  // namespace facebooth::test_support
