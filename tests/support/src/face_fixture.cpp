#include "facebooth/test_support/face_fixture.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/landmarks/extra_points.hpp"
#include "facebooth/landmarks/face_frame.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace facebooth::test_support {

namespace fs = std::filesystem;
using landmarks::kDetectedCount;
using landmarks::kPointCount;

namespace {

std::vector<int> readIctLandmarkVertices(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw FileError(file.string(), "cannot open the ICT landmark vertex list");
  const std::string key = "multipie68 68:";
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) != 0) continue;
    std::istringstream ss(line.substr(key.size()));
    std::vector<int> v;
    int i = 0;
    while (ss >> i) v.push_back(i);
    if (v.size() != static_cast<std::size_t>(kDetectedCount))
      throw FileError(file.string(), "the multipie68 line lists " + std::to_string(v.size()) + " vertices, not 68");
    return v;
  }
  throw FileError(file.string(), "no 'multipie68 68:' line");
}

FaceFixture buildIctFace() {
  const fs::path dir = fs::path(FACEBOOTH_DATA_DIR) / "scans" / "ict_facekit_neutral";
  io::ReadOptions opt;
  opt.units = io::Units::Centimetres;
  FaceFixture f;
  f.mesh = io::readMesh(dir / "generic_neutral_mesh.obj", opt);
  const std::vector<int> idx = readIctLandmarkVertices(dir / "landmark_vertex_indices.txt");
  for (int i = 0; i < kDetectedCount; ++i) {
    const int v = idx[static_cast<std::size_t>(i)];
    if (v < 0 || v >= f.mesh.V.rows())
      throw FileError((dir / "landmark_vertex_indices.txt").string(),
                      "landmark " + std::to_string(i) + " names vertex " + std::to_string(v) + " outside the mesh");
    auto& p = f.landmarks[i];
    p.rigMm = f.mesh.V.row(v).transpose();
    p.source = landmarks::Source::Detected;
    p.confidence = 1;
  }
  landmarks::refitFaceFrame(f.landmarks);
  landmarks::estimateExtraPoints(f.mesh, f.landmarks);
  return f;
}

}  // namespace

FaceFixture ictFace() {
  static const FaceFixture face = buildIctFace();
  return face;
}

FaceFixture mirrored(const FaceFixture& face) {
  if (!face.landmarks.hasFrame) throw InvalidInputError("mirrored: the fixture's landmarks have no face frame");
  const landmarks::FaceFrame& fr = face.landmarks.frame;
  const auto mirrorPoint = [&fr](const Eigen::Vector3d& rig) {
    Eigen::Vector3d p = fr.toFace(rig);
    p.x() = -p.x();
    return fr.toRig(p);
  };
  FaceFixture out;
  out.mesh = face.mesh;
  Mesh& m = out.mesh;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V.row(i) = mirrorPoint(face.mesh.V.row(i).transpose()).transpose();
  if (m.hasNormals()) {
    for (Eigen::Index i = 0; i < m.N.rows(); ++i) {
      Eigen::Vector3d n = fr.directionToFace(face.mesh.N.row(i).transpose());
      n.x() = -n.x();
      m.N.row(i) = (fr.R.transpose() * n).transpose();
    }
  }
  m.F.col(1).swap(m.F.col(2));
  if (m.FTC.rows() > 0) m.FTC.col(1).swap(m.FTC.col(2));

  out.landmarks = face.landmarks;  // frame, hasFrame, warnings
  for (int i = 0; i < kPointCount; ++i) {
    const landmarks::Landmark& src = face.landmarks[landmarks::mirrorIndex(i)];
    landmarks::Landmark& dst = out.landmarks[i];
    dst = src;
    if (src.rigMm.allFinite()) dst.rigMm = mirrorPoint(src.rigMm);
  }
  return out;
}

}  // namespace facebooth::test_support
