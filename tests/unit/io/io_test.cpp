// facebooth::io: every real scan loads with the right counts, texture and units; write→read round
// trips per format; a test per bad-file case; atomic writes; image RGB handling.
#include "facebooth/core/error.hpp"
#include "facebooth/io/atomic_file.hpp"
#include "facebooth/io/image_io.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/io/units.hpp"

#include <gtest/gtest.h>
#include <unistd.h>
#include <vtkCellArray.h>
#include <vtkFloatArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataWriter.h>
#include <vtkUnsignedCharArray.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iterator>
#include <numbers>
#include <sstream>
#include <string>

namespace fs = std::filesystem;
using namespace facebooth;
using namespace facebooth::io;

namespace {

const fs::path kScans = fs::path(FACEBOOTH_DATA_DIR) / "scans";

class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("facebooth_io_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path operator/(const std::string& name) const { return path_ / name; }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void writeText(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary);
  out << s;
}

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Expects readMesh(path) to throw a FileError whose message names the file and contains `problem`.
void expectFileError(const fs::path& path, const std::string& problem, const ReadOptions& options = {}) {
  try {
    readMesh(path, options);
    ADD_FAILURE() << path << ": no FileError, expected one about '" << problem << "'";
  } catch (const FileError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.filename().string()), std::string::npos) << "message does not name the file: " << what;
    EXPECT_NE(what.find(problem), std::string::npos) << "message does not say '" << problem << "': " << what;
  }
}

// A textured, coloured cylinder band with a UV seam (the column at u=0 and u=1 shares vertices)
// and smooth normals: exercises seam splitting, colours, normals and texture in every writer.
Mesh seamCylinder(int columns = 12, int rows = 5) {
  Mesh m;
  const int nv = columns * rows;
  m.V.resize(nv, 3);
  m.N.resize(nv, 3);
  m.C.resize(nv, 3);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < columns; ++c) {
      const double a = 2 * std::numbers::pi * c / columns;
      const int i = r * columns + c;
      m.V.row(i) << 80 * std::sin(a), 25.0 * r - 50.0, 80 * std::cos(a) + 0.123456789;
      m.N.row(i) << std::sin(a), 0, std::cos(a);
      m.C.row(i) << static_cast<std::uint8_t>(20 * c), static_cast<std::uint8_t>(40 * r), 200;
    }
  // UVs: (columns + 1) x rows grid; column `columns` duplicates column 0 with u = 1 (the seam).
  m.TC.resize((columns + 1) * rows, 2);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c <= columns; ++c) m.TC.row(r * (columns + 1) + c) << double(c) / columns, double(r) / (rows - 1);
  const int nf = 2 * columns * (rows - 1);
  m.F.resize(nf, 3);
  m.FTC.resize(nf, 3);
  int f = 0;
  for (int r = 0; r + 1 < rows; ++r)
    for (int c = 0; c < columns; ++c) {
      const int c1 = (c + 1) % columns;
      const int v00 = r * columns + c, v01 = r * columns + c1, v10 = (r + 1) * columns + c,
                v11 = (r + 1) * columns + c1;
      const int t00 = r * (columns + 1) + c, t01 = t00 + 1, t10 = t00 + columns + 1, t11 = t10 + 1;
      m.F.row(f) << v00, v01, v11;
      m.FTC.row(f++) << t00, t01, t11;
      m.F.row(f) << v00, v11, v10;
      m.FTC.row(f++) << t00, t11, t10;
    }
  m.texture = cv::Mat(8, 16, CV_8UC3);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 16; ++x)
      m.texture.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uchar>(16 * x), static_cast<uchar>(30 * y), 7);
  m.textureName = "band.png";
  return m;
}

// Same surface: per face, the corner positions (tolerance `tol` mm), UVs and colours agree.
void expectSameSurface(const Mesh& a, const Mesh& b, double tol, bool uv, bool colours) {
  ASSERT_EQ(a.F.rows(), b.F.rows());
  for (Eigen::Index f = 0; f < a.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      ASSERT_LE((a.V.row(a.F(f, k)) - b.V.row(b.F(f, k))).norm(), tol) << "face " << f << " corner " << k;
      if (uv) {
        ASSERT_LE((a.TC.row(a.FTC(f, k)) - b.TC.row(b.FTC(f, k))).norm(), 1e-6) << "uv of face " << f;
      }
      if (colours) {
        ASSERT_EQ(a.C.row(a.F(f, k)), b.C.row(b.F(f, k))) << "colour of face " << f;
      }
    }
}

bool sameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// ---------------------------------------------------------------------------------- real scans

struct ScanCase {
  const char* file;
  Eigen::Index vertices;
  Eigen::Index triangles;  // SOURCE.txt faces, quads counted as two triangles
  Eigen::Index uvs;        // TC rows (0 = no UVs)
  const char* texture;     // expected texture file name, "" = none
  double autoFactor;       // expected auto mm-per-unit; 0 = a free factor
  const char* textureOption = "";
};

class RealScan : public ::testing::TestWithParam<ScanCase> {};

TEST_P(RealScan, LoadsWithSourceCountsTextureAndAutoUnits) {
  const ScanCase& c = GetParam();
  const fs::path path = kScans / c.file;
  ASSERT_TRUE(fs::exists(path)) << "test data missing: " << path << " (set -DFACEBOOTH_DATA_DIR)";
  ReadOptions options;
  options.units = Units::Auto;
  options.texture = c.textureOption;
  ReadReport report;
  const Mesh m = readMesh(path, options, &report);
  RecordProperty("units", report.unitsSentence);  // in --gtest_output=xml, for the record
  EXPECT_EQ(m.vertexCount(), c.vertices);
  EXPECT_EQ(m.faceCount(), c.triangles);
  EXPECT_EQ(report.removedDegenerateFaces + report.removedDuplicateFaces, 0u);
  EXPECT_EQ(m.TC.rows(), c.uvs);
  EXPECT_EQ(m.hasUV(), c.uvs > 0);
  if (std::string(c.texture).empty()) {
    EXPECT_FALSE(m.hasTexture());
  } else {
    ASSERT_TRUE(m.hasTexture()) << report.format;
    EXPECT_EQ(m.texture.type(), CV_8UC3);
    EXPECT_EQ(report.textureFile.filename().string(), c.texture);
    // RGB order: the loaded texture is OpenCV's BGR image with channels swapped.
    const cv::Mat bgr = cv::imread(report.textureFile.string(), cv::IMREAD_COLOR);
    const cv::Vec3b p = bgr.at<cv::Vec3b>(bgr.rows / 2, bgr.cols / 2),
                    q = m.texture.at<cv::Vec3b>(bgr.rows / 2, bgr.cols / 2);
    EXPECT_EQ(p[0], q[2]);
    EXPECT_EQ(p[2], q[0]);
  }
  EXPECT_NO_THROW(validate(m));
  if (c.autoFactor > 0) {
    EXPECT_DOUBLE_EQ(report.mmPerUnit, c.autoFactor) << report.unitsSentence;
    EXPECT_NE(report.unitsSentence.find("auto units: treated as"), std::string::npos) << report.unitsSentence;
  } else {
    EXPECT_NE(report.unitsSentence.find("no standard unit"), std::string::npos) << report.unitsSentence;
  }
  // Whatever the factor, the head ends up adult-sized: the breadth (x) of the top 30 % and its
  // largest horizontal extent are in a plausible range (face-only meshes and half-heads included).
  const UnitGuess after = guessUnits(m);
  EXPECT_DOUBLE_EQ(after.mmPerUnit, 1.0) << "a scaled scan must read as millimetres: " << after.sentence;
  EXPECT_GE(after.headSizeMm, kMinHeadSizeMm);
  EXPECT_LE(after.headSizeMm, kMaxHeadSizeMm);
}

INSTANTIATE_TEST_SUITE_P(
    Scans, RealScan,
    ::testing::Values(ScanCase{"fran/fran_cut_full.vtk", 26460, 52260, 26460, "fran_texture_512.png", 1000,
                               "fran_texture_512.png"},
                      ScanCase{"fran/fran_cut.vtk", 2205, 4224, 2205, "fran_cut.png", 1000},
                      ScanCase{"fran/DERIVED_fran_cut_full.obj", 26460, 52260, 26460, "fran_texture_512.png", 1000},
                      ScanCase{"fran/DERIVED_fran_head_360.ply", 114284, 224017, 114284, "fran_texture_512.png", 1000},
                      ScanCase{"ict_facekit_neutral/generic_neutral_mesh.obj", 26719, 548 + 2 * 25836, 28911, "", 10},
                      ScanCase{"lee_perry_smith/LeePerrySmith.obj", 8838, 6 + 2 * 8833, 9218, "Map-COL.jpg", 0},
                      ScanCase{"mediapipe_canonical/canonical_face_model.obj", 468, 898, 468, "", 10}));

TEST(RealScanDetails, LeePerrySmithHeadBecomesAdultBreadth) {
  const fs::path path = kScans / "lee_perry_smith/LeePerrySmith.obj";
  ASSERT_TRUE(fs::exists(path)) << "test data missing: " << path << " (set -DFACEBOOTH_DATA_DIR)";
  ReadOptions options;
  options.units = Units::Auto;
  options.loadTexture = false;
  const Mesh m = readMesh(path, options);
  // Head breadth (x-extent of the top 30 %) of an adult: ~135-170 mm.
  const Aabb box = bounds(m);
  double lo = 1e9, hi = -1e9;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i)
    if (m.V(i, 1) >= box.max.y() - 0.3 * box.extent().y()) lo = std::min(lo, m.V(i, 0)), hi = std::max(hi, m.V(i, 0));
  EXPECT_GT(hi - lo, 135);
  EXPECT_LT(hi - lo, 170);
  EXPECT_TRUE(m.hasNormals());
}

// A z-up export of Lee's head (its top +z, its face -y) guesses the wrong unit read as it is: the unit rule measures
// the top of a y-up head. Turned y-up while read (ReadOptions::toYUp), it gives the y-up file's unit and vertices.
TEST(RealScanDetails, AZUpExportTurnedWhileReadKeepsItsUnit) {
  const fs::path path = kScans / "lee_perry_smith/LeePerrySmith.obj";
  ASSERT_TRUE(fs::exists(path)) << "test data missing: " << path << " (set -DFACEBOOTH_DATA_DIR)";
  TempDir dir;
  std::ifstream in(path);
  std::ofstream out(dir / "lee_zup.obj");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("mtllib", 0) == 0) continue;
    if (line.rfind("v ", 0) == 0 || line.rfind("vn ", 0) == 0) {
      std::istringstream ls(line);
      std::string tag;
      double x = 0, y = 0, z = 0;
      ls >> tag >> x >> y >> z;
      char buf[128];
      std::snprintf(buf, sizeof buf, "%s %.9g %.9g %.9g", tag.c_str(), x, -z, y);  // (x, y, z) -> (x, -z, y)
      out << buf << "\n";
    } else {
      out << line << "\n";
    }
  }
  out.close();
  ReadOptions options;
  options.units = Units::Auto;
  options.loadTexture = false;
  ReadReport upright, asItIs, turned;
  const Mesh original = readMesh(path, options, &upright);
  (void)readMesh(dir / "lee_zup.obj", options, &asItIs);
  EXPECT_NE(asItIs.mmPerUnit, upright.mmPerUnit);  // inches (x25.4) instead of x43.5
  options.toYUp << 1, 0, 0, 0, 0, 1, 0, -1, 0;     // (x, y, z) -> (x, z, -y): +z to +y
  const Mesh m = readMesh(dir / "lee_zup.obj", options, &turned);
  EXPECT_DOUBLE_EQ(turned.mmPerUnit, upright.mmPerUnit);
  ASSERT_EQ(m.V.rows(), original.V.rows());
  EXPECT_LT((m.V - original.V).cwiseAbs().maxCoeff(), 1e-3);
  ASSERT_EQ(m.N.rows(), original.N.rows());
  EXPECT_LT((m.N - original.N).cwiseAbs().maxCoeff(), 1e-6);
  // Only a rotation is accepted: a scale or a mirror would change the scan.
  for (const Eigen::Matrix3d& bad :
       {Eigen::Matrix3d(2.0 * Eigen::Matrix3d::Identity()), Eigen::Matrix3d(Eigen::Vector3d(1, 1, -1).asDiagonal())}) {
    options.toYUp = bad;
    EXPECT_THROW((void)readMesh(dir / "lee_zup.obj", options), InvalidInputError);
  }
}

TEST(RealScanDetails, ObjKeepsSeamsWithoutSplittingVertices) {
  const fs::path path = kScans / "ict_facekit_neutral/generic_neutral_mesh.obj";
  ASSERT_TRUE(fs::exists(path)) << "test data missing: " << path << " (set -DFACEBOOTH_DATA_DIR)";
  const Mesh m = readMesh(path);
  // More UVs than vertices means seams; the vertices stay the file's 26,719.
  EXPECT_GT(m.TC.rows(), m.V.rows());
  EXPECT_EQ(m.V.rows(), 26719);
  EXPECT_EQ(m.FTC.rows(), m.F.rows());
}

TEST(RealScanDetails, ExplicitUnitsAndScale) {
  const fs::path path = kScans / "mediapipe_canonical/canonical_face_model.obj";
  ASSERT_TRUE(fs::exists(path)) << "test data missing: " << path << " (set -DFACEBOOTH_DATA_DIR)";
  const Mesh raw = readMesh(path);
  ReadOptions cm;
  cm.units = Units::Centimetres;
  ReadReport report;
  const Mesh scaled = readMesh(path, cm, &report);
  EXPECT_DOUBLE_EQ(report.mmPerUnit, 10);
  EXPECT_NEAR((scaled.V - 10 * raw.V).cwiseAbs().maxCoeff(), 0, 1e-9);
  ReadOptions free;
  free.mmPerUnit = 3.5;
  const Mesh f = readMesh(path, free, &report);
  EXPECT_NEAR((f.V - 3.5 * raw.V).cwiseAbs().maxCoeff(), 0, 1e-9);
  EXPECT_NE(report.unitsSentence.find("explicit"), std::string::npos);
}

// ---------------------------------------------------------------------------------- units rule

TEST(GuessUnits, PicksStandardFactorsAndFallsBackToAFreeOne) {
  // A sphere "head" of radius r: head size 2r.
  auto sphere = [](double r) {
    Mesh m = seamCylinder();
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V.row(i) = m.V.row(i).normalized() * r;
    return m;
  };
  EXPECT_DOUBLE_EQ(guessUnits(sphere(0.09)).mmPerUnit, 1000);  // metres
  EXPECT_DOUBLE_EQ(guessUnits(sphere(9.0)).mmPerUnit, 10);     // centimetres
  EXPECT_DOUBLE_EQ(guessUnits(sphere(3.6)).mmPerUnit, 25.4);   // inches
  EXPECT_DOUBLE_EQ(guessUnits(sphere(90)).mmPerUnit, 1);       // millimetres
  const UnitGuess g = guessUnits(sphere(1.0));                 // 2 units: nothing fits
  EXPECT_FALSE(g.standardUnit);
  EXPECT_NEAR(g.headSizeMm, kTypicalHeadSizeMm, 1e-9);
  EXPECT_THROW(guessUnits(Mesh{}), InvalidInputError);
}

// ---------------------------------------------------------------------------------- round trips

TEST(RoundTrip, PlyKeepsVerticesFacesUvsColoursNormalsTexture) {
  TempDir dir;
  const Mesh m = seamCylinder();
  writeMesh(dir / "band.ply", m);
  ASSERT_TRUE(fs::exists(dir / "band.png"));
  EXPECT_NE(readText(dir / "band.ply").find("comment TextureFile band.png"), std::string::npos);
  ReadReport report;
  const Mesh r = readMesh(dir / "band.ply", {}, &report);
  EXPECT_EQ(report.format, "PLY binary_little_endian");
  // Seams are kept per face corner (a texcoord list), so the vertices and faces come back as they were.
  EXPECT_NE(readText(dir / "band.ply").find("property list uchar float texcoord"), std::string::npos);
  ASSERT_EQ(r.V.rows(), m.V.rows());
  EXPECT_EQ(r.F, m.F);
  EXPECT_LE((r.V - m.V).cwiseAbs().maxCoeff(), 1e-4);  // float precision at 80 mm
  ASSERT_TRUE(r.hasUV());
  for (Eigen::Index f = 0; f < m.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      EXPECT_LE((r.TC.row(r.FTC(f, k)) - m.TC.row(m.FTC(f, k))).cwiseAbs().maxCoeff(), 1e-6);
  expectSameSurface(m, r, 1e-4, true, true);
  ASSERT_TRUE(r.hasNormals());
  EXPECT_LE((r.N.topRows(m.V.rows()) - m.N).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_TRUE(sameImage(r.texture, m.texture));
  EXPECT_EQ(r.textureName, "band.png");
}

TEST(RoundTrip, PlyWithoutSeamsKeepsVertexOrder) {
  TempDir dir;
  Mesh m = seamCylinder();
  m.TC.resize(0, 2);
  m.FTC.resize(0, 3);
  m.texture.release();
  writeMesh(dir / "plain.ply", m);
  const Mesh r = readMesh(dir / "plain.ply");
  ASSERT_EQ(r.V.rows(), m.V.rows());
  EXPECT_EQ(r.F, m.F);
  EXPECT_EQ(r.C, m.C);
  EXPECT_FALSE(fs::exists(dir / "plain.png"));
}

TEST(RoundTrip, ObjIsExactWithPerCornerUvs) {
  TempDir dir;
  const Mesh m = seamCylinder();
  writeMesh(dir / "band.obj", m);
  ASSERT_TRUE(fs::exists(dir / "band.mtl"));
  ASSERT_TRUE(fs::exists(dir / "band.png"));
  const Mesh r = readMesh(dir / "band.obj");
  EXPECT_EQ(r.V, m.V);  // shortest round-trip text: bit-exact
  EXPECT_EQ(r.F, m.F);
  EXPECT_EQ(r.TC, m.TC);
  EXPECT_EQ(r.FTC, m.FTC);
  EXPECT_EQ(r.C, m.C);
  EXPECT_LE((r.N - m.N).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_TRUE(sameImage(r.texture, m.texture));
}

TEST(RoundTrip, GlbInMetresComesBackInMillimetres) {
  TempDir dir;
  const Mesh m = seamCylinder();
  writeMesh(dir / "band.glb", m);
  EXPECT_EQ(readText(dir / "band.glb").substr(0, 4), "glTF");
  ReadReport report;
  const Mesh r = readMesh(dir / "band.glb", {}, &report);
  EXPECT_DOUBLE_EQ(report.mmPerUnit, 1000);
  EXPECT_EQ(r.V.rows(), m.V.rows() + 5);
  EXPECT_LE((r.V.topRows(m.V.rows()) - m.V).cwiseAbs().maxCoeff(), 1e-4);
  expectSameSurface(m, r, 1e-4, true, true);
  EXPECT_TRUE(sameImage(r.texture, m.texture));
  ASSERT_TRUE(r.hasNormals());
  EXPECT_LE((r.N.topRows(m.V.rows()) - m.N).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(RoundTrip, StlKeepsGeometryAndWeldsCorners) {
  TempDir dir;
  const Mesh m = seamCylinder();
  writeMesh(dir / "band.stl", m);
  EXPECT_EQ(fs::file_size(dir / "band.stl"), 84u + 50u * static_cast<unsigned>(m.F.rows()));
  ReadReport report;
  const Mesh r = readMesh(dir / "band.stl", {}, &report);
  EXPECT_EQ(report.format, "STL binary");
  EXPECT_EQ(r.V.rows(), m.V.rows());  // welded back to one vertex per position
  expectSameSurface(m, r, 1e-4, false, false);
}

TEST(RoundTrip, AsciiStlIsReadAndWelded) {
  TempDir dir;
  writeText(
      dir / "quad.stl",
      "solid quad\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 1 0\n  endloop\n"
      " endfacet\n facet normal 0 0 1\n  outer loop\n   vertex 1 0 0\n   vertex 1 1 0\n   vertex 0 1 0\n  endloop\n"
      " endfacet\nendsolid quad\n");
  ReadReport report;
  const Mesh r = readMesh(dir / "quad.stl", {}, &report);
  EXPECT_EQ(report.format, "STL ascii");
  EXPECT_EQ(r.V.rows(), 4);
  EXPECT_EQ(r.F.rows(), 2);
}

TEST(RoundTrip, AsciiPlyWithQuadsColoursAndUvNames) {
  TempDir dir;
  writeText(dir / "quad.ply",
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
            "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty float texture_u\nproperty float "
            "texture_v\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
            "0 0 0 255 0 0 0 0\n1 0 0 0 255 0 1 0\n1 1 0 0 0 255 1 1\n0 1 0 9 9 9 0 1\n4 0 1 2 3\n");
  ReadReport report;
  const Mesh r = readMesh(dir / "quad.ply", {}, &report);
  EXPECT_EQ(report.format, "PLY ascii");
  ASSERT_EQ(r.F.rows(), 2);
  EXPECT_EQ(r.C(1, 1), 255);
  ASSERT_TRUE(r.hasUV());
  EXPECT_EQ(r.FTC, r.F);
  EXPECT_DOUBLE_EQ(r.TC(2, 0), 1.0);
}

TEST(RoundTrip, VtkLegacyTriangleStrips) {
  TempDir dir;
  writeText(
      dir / "strip.vtk",
      "# vtk DataFile Version 3.0\nstrip\nASCII\nDATASET POLYDATA\nPOINTS 5 float\n0 0 0 1 0 0 0 1 0 1 1 0 0 2 0\n"
      "TRIANGLE_STRIPS 1 6\n5 0 1 2 3 4\nPOINT_DATA 5\nTEXTURE_COORDINATES tc 2 float\n0 0 1 0 0 .5 1 .5 0 1\n");
  const Mesh r = readMesh(dir / "strip.vtk");
  ASSERT_EQ(r.F.rows(), 3);
  // All three strip triangles face the same way (+z).
  for (Eigen::Index f = 0; f < 3; ++f) {
    const Eigen::Vector3d a = r.V.row(r.F(f, 0)), b = r.V.row(r.F(f, 1)), c = r.V.row(r.F(f, 2));
    EXPECT_GT((b - a).cross(c - a).z(), 0) << "triangle " << f;
  }
  EXPECT_TRUE(r.hasUV());
}

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8 | (unsigned char)in[i + 2];
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], k[v & 63]};
  }
  if (i + 1 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16;
    out += {k[v >> 18], k[(v >> 12) & 63], '=', '='};
  } else if (i + 2 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8;
    out += {k[v >> 18], k[(v >> 12) & 63], k[(v >> 6) & 63], '='};
  }
  return out;
}

TEST(RoundTrip, GltfDefaultSceneWithNodeTransforms) {
  TempDir dir;
  const float tri[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::string buffer(reinterpret_cast<const char*>(tri), sizeof tri);
  // Scene 1 is the default: node 0 translated by (10,0,0); node 1 scaled x2 with child node 2
  // (translated by (0,5,0) in node 1's frame). Scene 0 (node 3, not default) must be ignored.
  const std::string json = R"({"asset":{"version":"2.0"},"scene":1,
    "scenes":[{"nodes":[3]},{"nodes":[0,1]}],
    "nodes":[{"mesh":0,"translation":[10,0,0]},{"scale":[2,2,2],"children":[2]},{"mesh":0,"translation":[0,5,0]},{"mesh":0}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
    "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36}],
    "buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,)" +
                           base64(buffer) + R"("}]})";
  writeText(dir / "two.gltf", json);
  ReadOptions raw;
  raw.mmPerUnit = 1;  // keep the file's numbers
  ReadReport report;
  const Mesh m = readMesh(dir / "two.gltf", raw, &report);
  ASSERT_EQ(m.F.rows(), 2);
  ASSERT_EQ(m.V.rows(), 6);
  EXPECT_EQ(m.V.row(1), Eigen::RowVector3d(11, 0, 0));  // translated
  EXPECT_EQ(m.V.row(3), Eigen::RowVector3d(0, 10, 0));  // 2 * (0 + (0,5,0))
  EXPECT_EQ(m.V.row(4), Eigen::RowVector3d(2, 10, 0));
  // Default units of glTF are metres.
  EXPECT_DOUBLE_EQ(readMesh(dir / "two.gltf").V(1, 0), 11000);
  // An accessor larger than its buffer is refused.
  std::string bad = json;
  bad.replace(bad.find("\"count\":3"), 9, "\"count\":4");
  writeText(dir / "bad.gltf", bad);
  expectFileError(dir / "bad.gltf", "glTF");
}

TEST(RoundTrip, PlyPerFaceTexcoordListAndBigEndian) {
  TempDir dir;
  writeText(dir / "tc.ply",
            "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 2\nproperty list uchar int vertex_indices\nproperty list uchar float texcoord\nend_header\n"
            "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2 6 0 0 1 0 1 1\n3 0 2 3 6 0.5 0 0.5 1 0 1\n");
  const Mesh m = readMesh(dir / "tc.ply");
  ASSERT_EQ(m.TC.rows(), 6);  // per corner, vertices 0 and 2 carry two UVs each (a seam)
  EXPECT_EQ(m.V.rows(), 4);
  EXPECT_EQ(m.TC.row(m.FTC(1, 0)), Eigen::RowVector2d(0.5, 0));
  EXPECT_EQ(m.TC.row(m.FTC(0, 0)), Eigen::RowVector2d(0, 0));

  std::string be =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
      "property double z\nelement face 1\nproperty list uchar ushort vertex_indices\nend_header\n";
  auto putBE = [&](const void* p, std::size_t n) {
    const char* c = static_cast<const char*>(p);
    for (std::size_t i = n; i-- > 0;) be.push_back(c[i]);
  };
  for (double v : {0.0, 0.0, 0.0, 2.5, 0.0, 0.0, 0.0, -3.25, 0.0}) putBE(&v, 8);
  be.push_back(3);
  for (std::uint16_t i : {0, 1, 2}) putBE(&i, 2);
  writeText(dir / "be.ply", be);
  const Mesh b = readMesh(dir / "be.ply");
  EXPECT_EQ(b.V.row(1), Eigen::RowVector3d(2.5, 0, 0));
  EXPECT_EQ(b.V.row(2), Eigen::RowVector3d(0, -3.25, 0));
  EXPECT_EQ(b.F.row(0), Eigen::RowVector3i(0, 1, 2));
}

// Files written by VTK's own vtkPolyDataWriter (format 5.1, OFFSETS/CONNECTIVITY), ASCII and
// BINARY, with texture coordinates and colours, read by our legacy parser.
TEST(RoundTrip, VtkLegacyWrittenByVtkAsciiAndBinary) {
  TempDir dir;
  const Mesh m = seamCylinder();
  vtkNew<vtkPoints> points;
  vtkNew<vtkFloatArray> tc;
  tc->SetNumberOfComponents(2);
  tc->SetName("tc");
  vtkNew<vtkUnsignedCharArray> colours;
  colours->SetNumberOfComponents(3);
  colours->SetName("rgb");
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    points->InsertNextPoint(m.V(i, 0), m.V(i, 1), m.V(i, 2));
    tc->InsertNextTuple2(0.5 * i / m.V.rows(), 0.25);
    colours->InsertNextTuple3(m.C(i, 0), m.C(i, 1), m.C(i, 2));
  }
  vtkNew<vtkCellArray> polys;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const vtkIdType ids[3] = {m.F(f, 0), m.F(f, 1), m.F(f, 2)};
    polys->InsertNextCell(3, ids);
  }
  vtkNew<vtkPolyData> pd;
  pd->SetPoints(points);
  pd->SetPolys(polys);
  pd->GetPointData()->SetTCoords(tc);
  pd->GetPointData()->SetScalars(colours);
  for (bool binary : {false, true}) {
    const fs::path file = dir / (binary ? "b.vtk" : "a.vtk");
    vtkNew<vtkPolyDataWriter> writer;
    writer->SetInputData(pd);
    writer->SetFileName(file.c_str());
    binary ? writer->SetFileTypeToBinary() : writer->SetFileTypeToASCII();
    ASSERT_EQ(writer->Write(), 1);
    ReadReport report;
    const Mesh r = readMesh(file, {}, &report);
    EXPECT_EQ(report.format, binary ? "VTK legacy binary" : "VTK legacy ascii");
    EXPECT_EQ(r.F, m.F);
    EXPECT_LE((r.V - m.V).cwiseAbs().maxCoeff(), 1e-4);
    EXPECT_EQ(r.C, m.C);
    ASSERT_TRUE(r.hasUV());
    EXPECT_NEAR(r.TC(10, 0), 0.5 * 10 / m.V.rows(), 1e-7);
  }
}

// ---------------------------------------------------------------------------------- bad files

TEST(BadFile, Nonexistent) {
  TempDir dir;
  expectFileError(dir / "nothing.ply", "does not exist");
  expectFileError(dir / "nothing.obj", "does not exist");
}

TEST(BadFile, Empty) {
  TempDir dir;
  for (const char* name : {"e.ply", "e.obj", "e.stl", "e.vtk", "e.glb"}) {
    writeText(dir / name, "");
    expectFileError(dir / name, "empty");
  }
}

TEST(BadFile, UnknownExtension) {
  TempDir dir;
  writeText(dir / "mesh.xyz", "1 2 3\n");
  expectFileError(dir / "mesh.xyz", "unknown mesh file extension");
}

TEST(BadFile, TruncatedBinaryPly) {
  TempDir dir;
  writeMesh(dir / "t.ply", seamCylinder());
  const std::string full = readText(dir / "t.ply");
  writeText(dir / "t.ply", full.substr(0, full.size() - 200));
  expectFileError(dir / "t.ply", "truncated");
  // Header declares far more than the file holds: refused before allocating, not a crash.
  writeText(dir / "huge.ply",
            "ply\nformat binary_little_endian 1.0\nelement vertex 2000000000\nproperty float x\n"
            "property float y\nproperty float z\nend_header\n0123456789");
  expectFileError(dir / "huge.ply", "truncated");
}

TEST(BadFile, TruncatedBinaryStl) {
  TempDir dir;
  writeMesh(dir / "t.stl", seamCylinder());
  const std::string full = readText(dir / "t.stl");
  writeText(dir / "t.stl", full.substr(0, full.size() - 75));
  expectFileError(dir / "t.stl", "truncated binary STL");
}

TEST(BadFile, TruncatedAsciiFiles) {
  TempDir dir;
  writeText(dir / "t.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n");
  expectFileError(dir / "t.ply", "truncated");
  writeText(dir / "t.vtk", "# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0\n");
  expectFileError(dir / "t.vtk", "truncated: POINTS declares 9 values");
}

TEST(BadFile, WrongMagicPngRenamed) {
  TempDir dir;
  cv::Mat img(4, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  writeImage(dir / "img.png", img);
  const std::string png = readText(dir / "img.png");
  const std::pair<const char*, const char*> cases[] = {{"a.ply", "not a PLY file"},  {"a.obj", "not a text OBJ file"},
                                                       {"a.stl", "not an STL file"}, {"a.vtk", "not a VTK legacy file"},
                                                       {"a.glb", "not a GLB file"},  {"a.gltf", "not a glTF file"}};
  for (auto [name, problem] : cases) {
    writeText(dir / name, png);
    expectFileError(dir / name, problem);
  }
}

TEST(BadFile, NanAndInfCoordinates) {
  TempDir dir;
  writeText(dir / "nan.obj", "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n");
  expectFileError(dir / "nan.obj", "non-finite");
  writeText(dir / "inf.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\ninf 0 0\n0 1 0\n3 0 1 2\n");
  expectFileError(dir / "inf.ply", "non-finite");
  Mesh m = seamCylinder();
  m.V(3, 1) = std::numeric_limits<double>::quiet_NaN();
  writeMesh(dir / "nan.glb", seamCylinder());
  EXPECT_THROW(writeMesh(dir / "nan2.glb", m), FileError);
}

TEST(BadFile, FaceIndexOutOfRange) {
  TempDir dir;
  writeText(dir / "oor.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
  expectFileError(dir / "oor.obj", "refers to vertex 7");
  writeText(dir / "oor.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
  expectFileError(dir / "oor.ply", "refers to vertex 3");
  writeText(dir / "oor.vtk",
            "# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\n"
            "POLYGONS 1 4\n3 0 1 9\n");
  expectFileError(dir / "oor.vtk", "refers to vertex 9");
  writeText(dir / "uv.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n");
  expectFileError(dir / "uv.obj", "texture coordinate 2");
}

TEST(BadFile, ZeroFaces) {
  TempDir dir;
  writeText(dir / "cloud.ply",
            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
            "end_header\n0 0 0\n1 0 0\n0 1 0\n");
  expectFileError(dir / "cloud.ply", "zero faces");
  writeText(dir / "cloud.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  expectFileError(dir / "cloud.obj", "zero faces");
  writeText(dir / "degenerate.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 1 2\n");
  expectFileError(dir / "degenerate.obj", "zero faces left");
}

TEST(BadFile, MissingTextureNamedByMtlOrPlyComment) {
  TempDir dir;
  writeText(dir / "t.mtl", "newmtl skin\nmap_Kd -s 1 1 1 skin_missing.png\n");
  writeText(dir / "t.obj",
            "mtllib t.mtl\nusemtl skin\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
  expectFileError(dir / "t.obj", "skin_missing.png");
  expectFileError(dir / "t.obj", "does not exist");
  ReadOptions noTexture;
  noTexture.loadTexture = false;
  EXPECT_EQ(readMesh(dir / "t.obj", noTexture).textureName, "skin_missing.png");  // geometry still readable on request

  writeText(dir / "t.ply",
            "ply\nformat ascii 1.0\ncomment TextureFile gone.jpg\nelement vertex 3\nproperty float x\n"
            "property float y\nproperty float z\nproperty float s\nproperty float t\nelement face 1\n"
            "property list uchar int vertex_indices\nend_header\n0 0 0 0 0\n1 0 0 1 0\n0 1 0 0 1\n3 0 1 2\n");
  expectFileError(dir / "t.ply", "gone.jpg");
  // A texture that exists but is not an image.
  writeText(dir / "gone.jpg", "not a jpeg");
  expectFileError(dir / "t.ply", "not a decodable image");
}

std::string objOf(const std::vector<Eigen::Vector3d>& v, const std::vector<std::array<int, 3>>& f) {
  std::string s;
  for (const auto& p : v)
    s += "v " + std::to_string(p.x()) + " " + std::to_string(p.y()) + " " + std::to_string(p.z()) + "\n";
  for (const auto& t : f)
    s += "f " + std::to_string(t[0] + 1) + " " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) + "\n";
  return s;
}

TEST(BadFile, NonManifoldGarbage) {
  TempDir dir;
  // Every triple of 6 points: each of the 15 edges is in 4 faces.
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i < 6; ++i) v.emplace_back(std::cos(i), std::sin(i), 0.1 * i * i);
  std::vector<std::array<int, 3>> f;
  for (int a = 0; a < 6; ++a)
    for (int b = a + 1; b < 6; ++b)
      for (int c = b + 1; c < 6; ++c) f.push_back({a, b, c});
  writeText(dir / "garbage.obj", objOf(v, f));
  expectFileError(dir / "garbage.obj", "non-manifold garbage");
}

TEST(BadFile, TriangleSoup) {
  TempDir dir;
  std::vector<Eigen::Vector3d> v;
  std::vector<std::array<int, 3>> f;
  for (int i = 0; i < 20; ++i) {
    v.emplace_back(3 * i, 0, 0);
    v.emplace_back(3 * i + 1, 0, 0);
    v.emplace_back(3 * i, 1, 0);
    f.push_back({3 * i, 3 * i + 1, 3 * i + 2});
  }
  writeText(dir / "soup.obj", objOf(v, f));
  expectFileError(dir / "soup.obj", "triangle soup");
}

TEST(BadFile, DegenerateAndDuplicateFacesAreRemovedWithWarnings) {
  TempDir dir;
  Mesh m = seamCylinder();
  m.TC.resize(0, 2);
  m.FTC.resize(0, 3);
  m.texture.release();
  writeMesh(dir / "clean.obj", m);
  // The first face again, rotated (same vertex set), twice; two faces that repeat a vertex.
  const std::string dupOfFirst = "f " + std::to_string(m.F(0, 1) + 1) + " " + std::to_string(m.F(0, 2) + 1) + " " +
                                 std::to_string(m.F(0, 0) + 1) + "\n";
  writeText(dir / "dirty.obj", readText(dir / "clean.obj") + dupOfFirst + dupOfFirst + "f 1 2 1\nf 5 5 5\n");
  ReadReport report;
  const Mesh r = readMesh(dir / "dirty.obj", {}, &report);
  EXPECT_EQ(report.removedDuplicateFaces, 2u);
  EXPECT_EQ(report.removedDegenerateFaces, 2u);
  EXPECT_EQ(r.F, m.F);
  EXPECT_GE(report.warnings.size(), 2u);
}

TEST(BadFile, MalformedNumbersAndGlb) {
  TempDir dir;
  writeText(dir / "bad.obj", "v 0 0 zero\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  expectFileError(dir / "bad.obj", "line 1");
  writeText(dir / "bad.glb", std::string("glTF\x02\0\0\0\xff\xff\0\0garbage", 19));
  expectFileError(dir / "bad.glb", "glTF");
  // A valid GLB cut short.
  writeMesh(dir / "ok.glb", seamCylinder());
  const std::string glb = readText(dir / "ok.glb");
  writeText(dir / "cut.glb", glb.substr(0, glb.size() / 2));
  expectFileError(dir / "cut.glb", "glTF");
}

// Cut or corrupted files of every format: a FileError or a valid mesh, never a crash, a hang or
// another exception type. Binary formats must always notice the cut.
TEST(BadFile, CutAndCorruptedFilesOfEveryFormat) {
  TempDir dir;
  const Mesh m = seamCylinder();
  std::string asciiStl = "solid band\n";
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    asciiStl += "facet normal 0 0 0\nouter loop\n";
    for (int k = 0; k < 3; ++k)
      asciiStl += "vertex " + std::to_string(m.V(m.F(f, k), 0)) + " " + std::to_string(m.V(m.F(f, k), 1)) + " " +
                  std::to_string(m.V(m.F(f, k), 2)) + "\n";
    asciiStl += "endloop\nendfacet\n";
  }
  asciiStl += "endsolid band\n";
  writeText(dir / "a.stl", asciiStl);
  EXPECT_EQ(readMesh(dir / "a.stl").F.rows(), m.F.rows());
  for (const char* name : {"c.ply", "c.obj", "c.stl", "c.glb", "a.stl"}) {
    if (std::string(name) != "a.stl") writeMesh(dir / name, m);
    const std::string full = readText(dir / name);
    const bool binary = std::string(name) != "c.obj" && std::string(name) != "a.stl";
    for (int tenth = 1; tenth < 10; ++tenth) {
      const fs::path cut = dir / ("cut_" + std::to_string(tenth) + "_" + name);
      writeText(cut, full.substr(0, full.size() * static_cast<std::size_t>(tenth) / 10));
      try {
        const Mesh r = readMesh(cut);
        EXPECT_FALSE(binary) << cut << ": a cut binary file was accepted";
        EXPECT_NO_THROW(validate(r));
      } catch (const FileError& e) {
        EXPECT_NE(std::string(e.what()).find(cut.filename().string()), std::string::npos);
      }
    }
    for (std::size_t at = 0; at < std::min<std::size_t>(full.size(), 400); at += 7) {
      std::string bad = full;
      bad[at] = static_cast<char>(bad[at] ^ 0x5A);
      const fs::path corrupt = dir / ("x_" + std::string(name));
      writeText(corrupt, bad);
      try {
        const Mesh r = readMesh(corrupt);
        EXPECT_NO_THROW(validate(r)) << corrupt << " byte " << at;
      } catch (const FileError&) {  // the expected outcome for most corruptions
      }
    }
  }
}

TEST(BadFile, CutVtkLegacyFileIsAlwaysRefused) {
  const fs::path source = kScans / "fran/fran_cut.vtk";
  ASSERT_TRUE(fs::exists(source)) << "test data missing: " << source << " (set -DFACEBOOTH_DATA_DIR)";
  TempDir dir;
  const std::string full = readText(source);
  for (int tenth = 1; tenth < 10; ++tenth) {
    const fs::path cut = dir / ("fran_cut_" + std::to_string(tenth) + ".vtk");
    writeText(cut, full.substr(0, full.size() * static_cast<std::size_t>(tenth) / 10));
    EXPECT_THROW(readMesh(cut), FileError) << cut;
  }
}

// ---------------------------------------------------------------------------------- atomic writes

std::size_t filesIn(const fs::path& dir) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(AtomicWrite, FailingWriterLeavesExistingFileUntouched) {
  TempDir dir;
  writeText(dir / "keep.ply", "old content");
  EXPECT_THROW(writeAtomically(dir / "keep.ply",
                               [](std::ostream& out) {
                                 out << "half a new fi";
                                 throw FileError("keep.ply", "simulated failure mid-write");
                               }),
               FileError);
  EXPECT_EQ(readText(dir / "keep.ply"), "old content");
  EXPECT_EQ(filesIn(dir.path()), 1u) << "the temporary file was left behind";
}

TEST(AtomicWrite, InvalidMeshDoesNotReplaceAnExistingFile) {
  TempDir dir;
  writeMesh(dir / "mesh.ply", seamCylinder());
  const std::string before = readText(dir / "mesh.ply");
  Mesh bad = seamCylinder();
  bad.F(0, 0) = 100000;
  try {
    writeMesh(dir / "mesh.ply", bad);
    ADD_FAILURE() << "no FileError";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("mesh.ply"), std::string::npos);
  }
  EXPECT_EQ(readText(dir / "mesh.ply"), before);
}

TEST(AtomicWrite, MissingFolderAndUnknownExtension) {
  TempDir dir;
  try {
    writeMesh(dir / "no/such/folder/m.obj", seamCylinder());
    ADD_FAILURE() << "no FileError";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  EXPECT_THROW(writeMesh(dir / "m.fbx", seamCylinder()), FileError);
}

TEST(AtomicWrite, OverwriteReplacesContent) {
  TempDir dir;
  writeText(dir / "m.stl", "old");
  writeMesh(dir / "m.stl", seamCylinder());
  EXPECT_EQ(readMesh(dir / "m.stl").F.rows(), seamCylinder().F.rows());
  EXPECT_EQ(filesIn(dir.path()), 1u);
}

TEST(AtomicWrite, TextureKeepsItsBarePngNameElseTheMeshStem) {
  TempDir dir;
  Mesh m = seamCylinder();
  m.textureName = "texture.png";
  writeMesh(dir / "mesh.ply", m);
  EXPECT_TRUE(fs::exists(dir / "texture.png"));
  EXPECT_FALSE(fs::exists(dir / "mesh.png"));
  EXPECT_EQ(readMesh(dir / "mesh.ply").textureName, "texture.png");
  m.textureName = "../elsewhere/skin.png";  // never written outside the mesh's folder
  writeMesh(dir / "other.obj", m);
  EXPECT_TRUE(fs::exists(dir / "other.png"));
}

TEST(AtomicFolder, FailingFillLeavesNoFolderAndKeepsAnExistingOne) {
  TempDir dir;
  const fs::path out = dir / "scan";
  EXPECT_THROW(writeFolderAtomically(out, false, "scan",
                                     [](const fs::path& staging) {
                                       writeText(staging / "half.txt", "half");
                                       throw FileError("half.txt", "simulated failure");
                                     }),
               FileError);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(filesIn(dir.path()), 0u) << "the staging folder was left behind";

  writeFolderAtomically(out, false, "scan", [](const fs::path& s) { writeText(s / "a.txt", "first"); });
  EXPECT_EQ(readText(out / "a.txt"), "first");
  try {
    writeFolderAtomically(out, false, "scan", [](const fs::path& s) { writeText(s / "a.txt", "second"); });
    ADD_FAILURE() << "an existing folder was replaced without overwrite";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("not empty"), std::string::npos) << e.what();
  }
  EXPECT_THROW(writeFolderAtomically(out, true, "scan", [](const fs::path&) { throw FileError("x", "fails"); }),
               FileError);
  EXPECT_EQ(readText(out / "a.txt"), "first");
  writeFolderAtomically(out, true, "scan", [](const fs::path& s) { writeText(s / "b.txt", "second"); });
  EXPECT_FALSE(fs::exists(out / "a.txt"));
  EXPECT_EQ(readText(out / "b.txt"), "second");
  EXPECT_EQ(filesIn(dir.path()), 1u);
}

// ---------------------------------------------------------------------------------- images

TEST(Image, PngRoundTripKeepsRgbOrder) {
  TempDir dir;
  cv::Mat rgb(2, 3, CV_8UC3, cv::Scalar(255, 10, 0));  // red in RGB
  writeImage(dir / "red.png", rgb);
  const cv::Mat native = cv::imread((dir / "red.png").string(), cv::IMREAD_COLOR);
  EXPECT_EQ(native.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 10, 255));  // OpenCV stores BGR
  const cv::Mat back = readImage(dir / "red.png");
  EXPECT_TRUE(sameImage(back, rgb));
}

// TGA, which OpenCV cannot decode, through stb_image: a 3x2 uncompressed 24-bit file (rows stored bottom-up, BGR),
// and an OBJ whose material names it.
TEST(Image, TgaTexturesAreRead) {
  TempDir dir;
  const cv::Vec3b rgb[2][3] = {{{255, 0, 0}, {0, 255, 0}, {0, 0, 255}}, {{10, 20, 30}, {40, 50, 60}, {70, 80, 90}}};
  // True colour, 3 x 2, bottom-left origin.
  std::vector<unsigned char> tga = {0, 0, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 3, 0, 2, 0, 24, 0};
  for (int row = 1; row >= 0; --row)
    for (int col = 0; col < 3; ++col)
      for (const int c : {2, 1, 0}) tga.push_back(rgb[row][col][c]);
  writeText(dir / "skin.tga", std::string(tga.begin(), tga.end()));
  const cv::Mat image = readImage(dir / "skin.tga");
  ASSERT_EQ(image.type(), CV_8UC3);
  ASSERT_EQ(image.size(), cv::Size(3, 2));
  for (int row = 0; row < 2; ++row)
    for (int col = 0; col < 3; ++col) EXPECT_EQ(image.at<cv::Vec3b>(row, col), rgb[row][col]) << row << "," << col;
  writeText(dir / "t.mtl", "newmtl skin\nmap_Kd skin.tga\n");
  writeText(dir / "t.obj",
            "mtllib t.mtl\nusemtl skin\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n");
  const Mesh m = readMesh(dir / "t.obj");
  ASSERT_TRUE(m.hasTexture());
  EXPECT_EQ(m.texture.at<cv::Vec3b>(1, 2), rgb[1][2]);
  // Not an image at all: a clear error naming the file and the formats.
  writeText(dir / "noise.tga", "not a targa file");
  try {
    (void)readImage(dir / "noise.tga");
    ADD_FAILURE() << "no FileError";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("noise.tga"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("TGA"), std::string::npos) << e.what();
  }
}

TEST(Image, JpegAndGreyAndErrors) {
  TempDir dir;
  cv::Mat grey(16, 16, CV_8UC1, cv::Scalar(128));
  writeImage(dir / "g.jpg", grey);
  const cv::Mat back = readImage(dir / "g.jpg");
  EXPECT_EQ(back.type(), CV_8UC3);
  EXPECT_NEAR(back.at<cv::Vec3b>(8, 8)[1], 128, 2);
  EXPECT_THROW(writeImage(dir / "g.bmp", grey), FileError);
  EXPECT_THROW(writeImage(dir / "e.png", cv::Mat()), FileError);
  EXPECT_THROW(writeImage(dir / "f.png", cv::Mat(2, 2, CV_32FC1)), FileError);
  writeText(dir / "fake.png", "not a png");
  try {
    readImage(dir / "fake.png");
    ADD_FAILURE() << "no FileError";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("fake.png"), std::string::npos);
  }
  EXPECT_THROW(readImage(dir / "absent.png"), FileError);
}

}  // namespace
