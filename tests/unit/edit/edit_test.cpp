// The edit layer: the control table, edit lists, and the editing engine's invariants on a real face: identity at 0,
// fixed vertices bit-identical, monotone response, order independence, exact return to the original, smooth
// borders, mirror symmetry, no folds at the slider extremes, and the bad-input behaviour; and every slider measured
// (issue 6: region figures, heat map, the anthropometry table after the edit).
//
// Without arguments the face is the ICT FaceKit neutral head with its annotated landmarks (tests/support, fast: the
// unit test). With a scan folder as argument (`edit_test SCAN_DIR`, the integration tests in
// tests/integration/edit.cmake) the same tests run on that reconstructed scan and its landmarks.json.
#include "facebooth/core/error.hpp"
#include "facebooth/deform/quality.hpp"
#include "facebooth/edit/controls.hpp"
#include "facebooth/edit/edit_list.hpp"
#include "facebooth/edit/editor.hpp"
#include "facebooth/landmarks/points.hpp"
#include "facebooth/landmarks/landmarks_json.hpp"
#include "facebooth/measure/anthropometry.hpp"
#include "facebooth/measure/heat_map.hpp"
#include "facebooth/measure/region_figures.hpp"
#include "facebooth/reconstruct/reconstruct.hpp"
#include "facebooth/test_support/face_fixture.hpp"
#include "facebooth/test_support/subdivide.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>

namespace facebooth::edit {
namespace {

namespace pt = landmarks::pt;

std::string g_scanDir;  // empty: the ICT head

// The ICT head with its annotated landmarks. Its own mesh is coarse (26k vertices for the whole head: 2-3 mm edges, a
// nose bridge core of two vertices across); subdivided once (105k vertices) it has a booth scan's resolution.
const test_support::FaceFixture& ictHead() {
  static const test_support::FaceFixture head = [] {
    test_support::FaceFixture f = test_support::ictFace();
    if (std::getenv("EDIT_TEST_COARSE") == nullptr) f.mesh = test_support::subdivideMidpoint(f.mesh);
    return f;
  }();
  return head;
}

// The face under test: the scan folder given on the command line, or the ICT head.
const test_support::FaceFixture& faceUnderTest() {
  if (g_scanDir.empty()) return ictHead();
  static const test_support::FaceFixture face = [] {
    reconstruct::ScanFolder scan = reconstruct::readScanFolder(g_scanDir);
    if (!scan.landmarks) throw FileError(scan.dir / "landmarks.json", "missing");
    return test_support::FaceFixture{std::move(scan.mesh), std::move(*scan.landmarks)};
  }();
  return face;
}

// One editor per process on the face (its precompute is the expensive part).
// Edge hops from v to the nearest vertex on an open edge (FaceContext::onBoundary), up to 40; 40 = none that close.
int hopsToOpenEdge(const regions::FaceContext& face, int v) {
  std::vector<int> hops(face.neighbours.size(), -1);
  std::vector<int> frontier{v};
  hops[static_cast<std::size_t>(v)] = 0;
  for (int h = 0; h < 40 && !frontier.empty(); ++h) {
    std::vector<int> next;
    for (int u : frontier) {
      if (face.onBoundary[static_cast<std::size_t>(u)]) return h;
      for (int w : face.neighbours[static_cast<std::size_t>(u)])
        if (hops[static_cast<std::size_t>(w)] < 0) {
          hops[static_cast<std::size_t>(w)] = h + 1;
          next.push_back(w);
        }
    }
    frontier = std::move(next);
  }
  return 40;
}

Editor& ictEditor() {
  static Editor editor(faceUnderTest().mesh, faceUnderTest().landmarks);
  return editor;
}

// A moderate value of a slider (a third of the way to its larger end), the value the smoothness target names.
double moderate(const SliderSpec& s) { return (std::abs(s.max) >= std::abs(s.min) ? s.max : s.min) / 3.0; }

double meanCoreMove(const Editor& e, const EditOutcome& o) {
  double sum = 0;
  for (int v : o.core) sum += (o.V.row(v) - e.original().V.row(v)).norm();
  return o.core.empty() ? 0.0 : sum / static_cast<double>(o.core.size());
}

bool bitIdentical(const MatX3d& a, const MatX3d& b, const std::vector<char>* onlyWhere = nullptr) {
  for (Eigen::Index v = 0; v < a.rows(); ++v) {
    if (onlyWhere && !(*onlyWhere)[static_cast<std::size_t>(v)]) continue;
    for (int c = 0; c < 3; ++c)
      if (std::memcmp(&a(v, c), &b(v, c), sizeof(double)) != 0) return false;
  }
  return true;
}

TEST(Controls, TableIsWellFormed) {
  std::set<std::string> names;
  for (const ControlSpec& c : controls()) {
    EXPECT_TRUE(names.insert(c.name).second) << c.name;
    EXPECT_GE(c.sliders.size(), 1u) << c.name;
    EXPECT_LE(c.sliders.size(), 3u) << c.name << ": the design card allows at most 3 sliders";
    for (const SliderSpec& s : c.sliders) {
      EXPECT_TRUE(s.unit == "mm" || s.unit == "deg") << c.name << "." << s.name;
      EXPECT_LT(s.min, s.max) << c.name << "." << s.name;
      EXPECT_GE(s.defaultValue, s.min);
      EXPECT_LE(s.defaultValue, s.max);
      if (!s.geometry) {
        EXPECT_EQ(s.defaultValue, 0.0) << c.name << "." << s.name << ": a displacement slider's identity is 0";
        EXPECT_LT(s.min, 0.0);
        EXPECT_GT(s.max, 0.0);
      }
      EXPECT_FALSE(s.description.empty());
    }
  }
  for (const char* part : {"eyes", "nose_bridge", "nose_tip", "alae", "upper_lip", "lower_lip", "forehead",
                           "masseter", "apple_cheeks", "chin", "double_chin"}) {
    EXPECT_TRUE(std::any_of(controls().begin(), controls().end(), [&](const ControlSpec& c) { return c.part == part; }))
        << part;
  }
  EXPECT_THROW(control("nose_job"), InvalidInputError);
  EXPECT_THROW(control("chin").slider("width"), InvalidInputError);
}

TEST(EditList, SettingsParseAndRoundTrip) {
  const SliderSetting s = parseSetting("nose_bridge.height=1.5");
  EXPECT_EQ(s.control, "nose_bridge");
  EXPECT_EQ(s.slider, "height");
  EXPECT_EQ(s.value, 1.5);
  EXPECT_EQ(parseSetting(formatSetting(s)), s);
  for (const char* bad : {"nose_bridge.height", "nose_bridge=1", "nose_bridge.height=abc", "nose_bridge.height=1x",
                          "nose.height=1", "nose_bridge.width=1", "nose_bridge.height=nan", ".height=1"})
    EXPECT_THROW(parseSetting(bad), InvalidInputError) << bad;
  const EditList edits{{"chin", "projection", 2.0}, {"eyes", "size", -0.5}, {"chin", "projection", 1.0}};
  std::string preset;
  EXPECT_EQ(parseEdits(formatEdits(edits, "paper"), "mem", &preset), edits);
  EXPECT_EQ(preset, "paper");
  EXPECT_THROW(parseEdits("{\"format\": \"facebooth-edits\", \"version\": 1, \"preset\": \"p\", \"edits\": "
                          "[{\"control\": \"chin\", \"slider\": \"width\", \"value\": 1}]}",
                          "bad.json"),
               FileError);
  EXPECT_THROW(parseEdits("{\"format\": \"something-else\"}", "bad.json"), FileError);
  EXPECT_THROW(parseEdits("not json", "bad.json"), FileError);
}

TEST(EditList, ResolveTakesTheLastValueAndClamps) {
  const EditState s = resolve({{"chin", "projection", 2.0}, {"chin", "projection", 1.0}, {"eyes", "size", 99.0}});
  EXPECT_EQ(s.value("chin", "projection"), 1.0);
  EXPECT_EQ(s.value("eyes", "size"), control("eyes").slider("size").max);
  ASSERT_EQ(s.clamped.size(), 1u);
  EXPECT_NE(s.clamped[0].find("eyes.size=99 clamped to"), std::string::npos) << s.clamped[0];
  EXPECT_TRUE(s.active("chin"));
  EXPECT_FALSE(s.active("forehead"));
  // A geometry slider alone moves nothing.
  EXPECT_FALSE(resolve({{"apple_cheeks", "radius", 15.0}}).active("apple_cheeks"));
  // Back to the default: inactive again, and no clamp reported for the overwritten value.
  const EditState back = resolve({{"eyes", "size", 99.0}, {"eyes", "size", 0.0}});
  EXPECT_FALSE(back.active("eyes"));
  EXPECT_TRUE(back.clamped.empty());
}

TEST(Editor, EveryControlIsAvailableOnARealFace) {
  for (const ControlStatus& s : ictEditor().status()) EXPECT_TRUE(s.available) << s.control << ": " << s.reason;
}

TEST(Editor, IdentityAtZeroIsBitExact) {
  Editor& e = ictEditor();
  EXPECT_TRUE(bitIdentical(e.apply(EditList{}).V, e.original().V));
  EXPECT_TRUE(bitIdentical(e.apply(EditList{{"chin", "projection", 0.0}, {"apple_cheeks", "radius", 16.0}}).V,
                           e.original().V));
}

// For every control and slider: fixed vertices bit-identical, the core moves, a larger value moves it further,
// back to 0 is the exact original, the extremes fold nothing, and the borders stay smooth at moderate values.
TEST(Editor, EverySliderKeepsTheInvariants) {
  Editor& e = ictEditor();
  // EDIT_ONLY=upper_lip,lower_lip (diagnostics with EDIT_SEAMS) runs those controls only.
  const char* onlyEnv = std::getenv("EDIT_ONLY");
  const std::string only = onlyEnv && *onlyEnv ? "," + std::string(onlyEnv) + "," : "";
  for (const ControlSpec& c : controls()) {
    if (!only.empty() && only.find("," + c.name + ",") == std::string::npos) continue;
    for (const SliderSpec& s : c.sliders) {
      if (s.geometry) continue;
      SCOPED_TRACE(c.name + "." + s.name);
      const double m = moderate(s);
      const EditOutcome small = e.apply(EditList{{c.name, s.name, 0.5 * m}});
      const EditOutcome mid = e.apply(EditList{{c.name, s.name, m}});
      ASSERT_FALSE(mid.core.empty());
      std::vector<char> moving(static_cast<std::size_t>(e.original().vertexCount()), 0);
      for (int v : mid.core) moving[static_cast<std::size_t>(v)] = 1;
      for (int v : mid.band) moving[static_cast<std::size_t>(v)] = 1;
      std::vector<char> fixed(moving.size());
      for (std::size_t i = 0; i < moving.size(); ++i) fixed[i] = !moving[i];
      EXPECT_TRUE(bitIdentical(mid.V, e.original().V, &fixed)) << "a fixed vertex moved";
      const double a = meanCoreMove(e, small), b = meanCoreMove(e, mid);
      EXPECT_GT(a, 0.0);
      EXPECT_GT(b, 1.5 * a) << "not monotone: " << a << " then " << b << " mm";
      EXPECT_TRUE(bitIdentical(e.apply(EditList{{c.name, s.name, m}, {c.name, s.name, 0.0}}).V, e.original().V));
      // Smooth borders: the dihedral change across the core's and the band's borders.
      std::vector<int> region = mid.core;
      region.insert(region.end(), mid.band.begin(), mid.band.end());
      std::sort(region.begin(), region.end());
      std::vector<int> seams = deform::innerBorder(e.original(), mid.core);
      for (int v : deform::outerBorder(e.original(), mid.core)) seams.push_back(v);
      for (int v : deform::innerBorder(e.original(), region)) seams.push_back(v);
      for (int v : deform::outerBorder(e.original(), region)) seams.push_back(v);
      std::array<int, 2> worst{};
      const double dihedral = deform::maxDihedralChangeDeg(e.original(), mid.V, seams, 0.05, 0.02, &worst);
      if (std::getenv("EDIT_SEAMS")) {
        if (worst[0] >= 0) {
          const Eigen::Vector3d p = e.face().V.row(worst[0]);  // face frame, mm
          const auto role = [&](int v) {
            return std::binary_search(mid.core.begin(), mid.core.end(), v)   ? "core"
                   : std::binary_search(mid.band.begin(), mid.band.end(), v) ? "band"
                                                                             : "fixed";
          };
          std::printf("   worst seam edge %d-%d (%s-%s) %.2f deg at face (%.1f, %.1f, %.1f), %d edge hops from the open edge\n",
                      worst[0], worst[1], role(worst[0]), role(worst[1]), dihedral, p.x(), p.y(), p.z(),
                      hopsToOpenEdge(e.face(), worst[0]));
        }
      }
      if (std::getenv("EDIT_SEAMS"))
        std::printf("   seams: core in %.2f out %.2f, region in %.2f out %.2f, all core %.2f, all band %.2f\n",
                    deform::maxDihedralChangeDeg(e.original(), mid.V, deform::innerBorder(e.original(), mid.core)),
                    deform::maxDihedralChangeDeg(e.original(), mid.V, deform::outerBorder(e.original(), mid.core)),
                    deform::maxDihedralChangeDeg(e.original(), mid.V, deform::innerBorder(e.original(), region)),
                    deform::maxDihedralChangeDeg(e.original(), mid.V, deform::outerBorder(e.original(), region)),
                    deform::maxDihedralChangeDeg(e.original(), mid.V, mid.core),
                    deform::maxDihedralChangeDeg(e.original(), mid.V, mid.band));
      // The target: 5 degrees at moderate values, held on the subdivided ICT head and on every reconstructed
      // scan (worst 4.6 on both, appliance/edit/README.md "Measured"). FACEBOOTH_EDIT_SEAM_LIMIT_DEG overrides the
      // limit for a survey (EDIT_SEAMS) of a face beyond the shared ones.
      const char* limit = std::getenv("FACEBOOTH_EDIT_SEAM_LIMIT_DEG");
      EXPECT_LE(dihedral, limit ? std::atof(limit) : 5.0);
      std::printf("%-20s %-11s core %6zu band %6zu  moderate %6.2f: mean core move %.3f mm, seam dihedral change %.2f deg\n",
                  c.name.c_str(), s.name.c_str(), mid.core.size(), mid.band.size(), m, b, dihedral);
      // The extremes fold nothing: apply() refuses an edit that flips or collapses a judged triangle (the scan's own
      // slivers and chips, whose normals turn with a micrometre of motion, are judged with their neighbours).
      for (double extreme : {s.min, s.max}) {
        try {
          e.apply(EditList{{c.name, s.name, extreme}});
        } catch (const EditError& err) {
          ADD_FAILURE() << "at " << extreme << ": " << err.what();
        }
      }
    }
  }
}

// Issue 6 on every control: the table, the region figures and the heat map of each slider at its moderate value,
// on the face under test (the ICT head here; every reconstructed shared scan in the integration tests). The region
// figures are consistent with each other and with the heat map; a row measurable before the edit stays measurable
// after it (a moderate edit must not make the table lose a row); the rows the control's points do not touch and
// whose surface the edit did not reach keep their value.
TEST(Editor, EverySliderIsMeasured) {
  Editor& e = ictEditor();
  const Mesh& original = e.original();
  const landmarks::LandmarkSet& set = faceUnderTest().landmarks;
  measure::MeasureOptions fast;
  fast.landmarkUncertainty = false;  // the term is tested in measure_face_ict_test; here the values only
  const std::vector<measure::Measurement> before = measure::measureFace(original, set, fast);
  for (const ControlSpec& c : controls()) {
    for (const SliderSpec& s : c.sliders) {
      if (s.geometry) continue;
      SCOPED_TRACE(c.name + "." + s.name);
      const EditOutcome out = e.apply(EditList{{c.name, s.name, moderate(s)}});
      std::vector<int> moved;
      for (Eigen::Index v = 0; v < original.vertexCount(); ++v)
        if (out.V.row(v) != original.V.row(v)) moved.push_back(static_cast<int>(v));
      ASSERT_FALSE(moved.empty());
      const measure::RegionFigures f = measure::regionFigures(original, out.V, moved);
      EXPECT_EQ(f.vertexCount, static_cast<int>(moved.size()));
      EXPECT_GT(f.areaBeforeCm2, 0.0);
      EXPECT_GT(f.maxDisplacementMm, 0.0);
      EXPECT_GE(f.maxDisplacementMm, f.meanDisplacementMm);
      EXPECT_LE(std::abs(f.meanNormalDisplacementMm), f.meanDisplacementMm + 1e-12);
      // The volume is at most the region's area times its largest move (1 cm² × 1 mm = 0.1 ml), and where the region
      // moves mostly one way along its normals it has that sign.
      EXPECT_LE(std::abs(f.volumeMl), 0.1 * std::max(f.areaBeforeCm2, f.areaAfterCm2) * f.maxDisplacementMm + 1e-9);
      if (std::abs(f.meanNormalDisplacementMm) > 0.5 * f.meanDisplacementMm) {
        EXPECT_EQ(f.volumeMl > 0, f.meanNormalDisplacementMm > 0) << f.volumeMl << " ml, mean normal move "
                                                                    << f.meanNormalDisplacementMm << " mm";
      }
      // The heat map: zero off the region, finite, never beyond the largest move.
      const Eigen::VectorXd nd = measure::normalDisplacement(original, out.V);
      ASSERT_EQ(nd.size(), original.vertexCount());
      EXPECT_TRUE(nd.allFinite());
      EXPECT_LE(nd.cwiseAbs().maxCoeff(), f.maxDisplacementMm + 1e-9);
      std::vector<char> inRegion(static_cast<std::size_t>(original.vertexCount()), 0);
      for (int v : moved) inRegion[static_cast<std::size_t>(v)] = 1;
      double offRegion = 0;
      for (Eigen::Index v = 0; v < nd.size(); ++v)
        if (!inRegion[static_cast<std::size_t>(v)]) offRegion = std::max(offRegion, std::abs(nd[v]));
      EXPECT_EQ(offRegion, 0.0);
      // The table after the edit: every row measurable before stays measurable.
      Mesh edited = original;
      edited.V = out.V;
      const std::vector<measure::Measurement> after =
          measure::measureFace(edited, measure::moveLandmarks(set, original, out.V), fast);
      ASSERT_EQ(after.size(), before.size());
      int changed = 0;
      for (std::size_t i = 0; i < before.size(); ++i) {
        if (!before[i].valid) continue;
        EXPECT_TRUE(after[i].valid) << before[i].name << " lost: " << after[i].reason;
        if (after[i].valid && after[i].value != before[i].value) ++changed;
      }
      EXPECT_GT(changed, 0) << "the edit changed no measurement";
      std::printf("%-20s %-11s %6d vertices: area %+.4f cm², volume %+.4f ml, max %.3f mm; %d rows changed\n",
                  c.name.c_str(), s.name.c_str(), f.vertexCount, f.areaChangeCm2, f.volumeMl, f.maxDisplacementMm,
                  changed);
    }
  }
}

// A survey, not a test (EDIT_SURVEY=1): per slider the largest value of the range that folds nothing, and the seam
// dihedral change at a third of the range; used to set the ranges and read in the README.
TEST(Editor, Survey) {
  if (!std::getenv("EDIT_SURVEY")) GTEST_SKIP() << "set EDIT_SURVEY=1 to print the survey";
  Editor& e = ictEditor();
  for (const ControlSpec& c : controls())
    for (const SliderSpec& s : c.sliders) {
      if (s.geometry) continue;
      std::printf("%-20s %-11s", c.name.c_str(), s.name.c_str());
      for (double f : {-1.0, -0.66, -0.33, 0.33, 0.66, 1.0}) {
        const double v = f < 0 ? -f * s.min : f * s.max;
        try {
          const EditOutcome o = e.apply(EditList{{c.name, s.name, v}});
          std::vector<int> seams = deform::innerBorder(e.original(), o.core);
          for (int u : deform::outerBorder(e.original(), o.core)) seams.push_back(u);
          std::printf(" %6.2f:%5.1f", v, deform::maxDihedralChangeDeg(e.original(), o.V, seams));
        } catch (const EditError& err) {
          std::printf(" %6.2f:FOLD ", v);
        }
      }
      std::printf("\n");
    }
}

// The lip fullness profile on one lip at 1 mm, in the middle of the lip's width (no sideways taper there), at
// the normalised height t from the contact line (0) to the vermilion border (1): the parabola 1 - (t - 1/2)² over
// the middle half, mirrored beyond a quarter from either line, so a core vertex on a line comes forward by 7/8 of
// the crest (the paper's parabola: 0; the span-2 parabola before: 3/4) and the crest by the full value. On a lip
// less than 2.5 mm high at the midline (at the reference face) the crest's lead shrinks by bend = (h / 2.5 mm)²
// (operators.cpp, kLipMinHeightMm). Returns the lip's midline height h (mm).
double checkLipProfile(Editor& e, bool upper) {
  const regions::FaceContext& face = e.face();
  const regions::LipLines lines = regions::lipLines(face);
  const regions::LipLine& borderLine = upper ? lines.upperBorder : lines.lowerBorder;
  const double xm = face.point(upper ? pt::kLabialeSuperius : pt::kLabialeInferius).x();
  const double hm = std::abs(borderLine.at(xm) - lines.contact.at(xm));
  const double bend = std::min(1.0, std::pow(hm / (2.5 * face.scale), 2));
  const auto parabola = [](double t) { return 1.0 - (t - 0.5) * (t - 0.5); };
  const auto profile = [&](double t) {
    const double p = t < 0.25   ? 2 * parabola(0.25) - parabola(0.5 - t)
                     : t > 0.75 ? 2 * parabola(0.75) - parabola(1.5 - t)
                                : parabola(t);
    return 1.0 - bend * (1.0 - p);
  };
  const EditOutcome o = e.apply(EditList{{upper ? "upper_lip" : "lower_lip", "fullness", 1.0}});
  const Eigen::Matrix3d& R = face.landmarks.frame.R;
  double xMin = 1e9, xMax = -1e9;
  for (int v : o.core) {
    xMin = std::min(xMin, face.V(v, 0));
    xMax = std::max(xMax, face.V(v, 0));
  }
  int nearLines = 0, crest = 0;
  for (int v : o.core) {
    const double x = face.V(v, 0), y = face.V(v, 1);
    if (std::abs(2 * x - xMin - xMax) > 0.4 * (xMax - xMin)) continue;  // the taper
    const double c = lines.contact.at(x), b = borderLine.at(x);
    const double t = (y - c) / (b - c);
    if (t < 0 || t > 1) continue;
    const double dz = (R * (o.V.row(v) - e.original().V.row(v)).transpose()).z();  // face-frame z move
    EXPECT_NEAR(dz, profile(t), 1e-9) << "vertex " << v << " t " << t << " bend " << bend;
    if (t < 0.3 || t > 0.7) ++nearLines;
    if (std::abs(t - 0.5) < 0.15) ++crest;
  }
  EXPECT_GT(nearLines, 3);
  EXPECT_GT(crest, 3);
  return hm;
}

// The lip fullness profile turns flat towards both of the lip's lines (the contact crease, the vermilion border):
// a core vertex next to a line comes forward by 7/8 of the crest (the paper's parabola: 0; the span-2 parabola
// before: 3/4), the crest by the full value; on a thin lip (fran360's smiling upper lip) the borders by more.
TEST(Editor, LipFullnessReachesTheLipLinesFlat) {
  for (const bool upper : {true, false}) {
    SCOPED_TRACE(upper ? "upper" : "lower");
    checkLipProfile(ictEditor(), upper);
  }
}

// A thin lip keeps the curvature of a 2.5 mm one. The ICT head's upper lip is thinned to 1.5 mm at the midline
// (its vermilion border's landmarks 49-53 moved down in the face frame): the crest still comes forward by the
// slider's value, the borders by 0.95 of it instead of 7/8 (the full 1/8 would give the profile 2.8 times a 2.5 mm
// lip's curvature), and the seams stay smooth (on this head 1.4 degrees at the moderate value; 2.7 without the cap;
// fran360's 1.9 mm lip, the case that needed it: 4.1-5.9 -> 2.3-2.9 over five noise seeds). Always on the head, also
// when edit_test is given a scan: a reconstructed scan's lip thinned this way (its core box moved with the landmarks)
// is no face the booth sees.
TEST(Editor, AThinLipKeepsTheProfileCurvatureOfA25mmLip) {
  const test_support::FaceFixture& f = ictHead();
  landmarks::LandmarkSet thin = f.landmarks;
  const regions::FaceContext face = regions::makeFaceContext(f.mesh, f.landmarks, regions::defaultPreset());
  const regions::LipLines lines = regions::lipLines(face);
  const double xm = face.point(pt::kLabialeSuperius).x();
  const double drop = lines.upperBorder.at(xm) - lines.contact.at(xm) - 1.5 * face.scale;
  ASSERT_GT(drop, 0.5) << "the ICT head's upper lip is already thin";
  const Eigen::Vector3d down = thin.frame.R.transpose() * Eigen::Vector3d(0, -drop, 0);  // rig frame
  for (int i = 49; i <= 53; ++i) thin.points[static_cast<std::size_t>(i)].rigMm += down;
  Editor e(f.mesh, thin);
  const double hm = checkLipProfile(e, true);
  EXPECT_NEAR(hm, 1.5 * face.scale, 1e-6);
  const EditOutcome o = e.apply(EditList{{"upper_lip", "fullness", moderate(control("upper_lip").slider("fullness"))}});
  std::vector<int> seams = deform::innerBorder(e.original(), o.core);
  for (int v : deform::outerBorder(e.original(), o.core)) seams.push_back(v);
  const double dihedral = deform::maxDihedralChangeDeg(e.original(), o.V, seams, 0.05, 0.02);
  std::printf("thinned upper lip (%.2f mm): core seams %.2f deg at the moderate fullness\n", hm, dihedral);
  EXPECT_LE(dihedral, 5.0);
}

TEST(Editor, ControlsComposeInAnyOrder) {
  Editor& e = ictEditor();
  const EditList a{{"nose_bridge", "height", 1.5}, {"nose_tip", "projection", 1.0}, {"chin", "projection", 2.0},
                   {"nose_tip_curvature", "curvature", 0.5}};
  EditList b(a.rbegin(), a.rend());
  const EditOutcome oa = e.apply(a), ob = e.apply(b);
  EXPECT_TRUE(bitIdentical(oa.V, ob.V));
  EXPECT_EQ(oa.active.size(), 4u);
  // One solve over the union: the result differs from either control alone, and is smooth.
  EXPECT_FALSE(bitIdentical(oa.V, e.apply(EditList{{"chin", "projection", 2.0}}).V));
  EXPECT_TRUE(deform::foldedFaces(e.original(), oa.V).empty());
  // Every tick of a cached partition gives the same answer as the first (the response basis is exact).
  const EditOutcome again = e.apply(a);
  EXPECT_EQ(again.factorMs, 0.0);
  EXPECT_TRUE(bitIdentical(again.V, oa.V));
}

TEST(Editor, TickUpdatesTheLivePositionsAsApplyDoes) {
  // The interactive path gives apply()'s positions bit for bit, through partition changes and back to zero, and a
  // refused tick leaves the live positions as they were.
  Editor e(faceUnderTest().mesh, faceUnderTest().landmarks);  // its own editor: live positions start at the original
  EXPECT_TRUE(bitIdentical(e.livePositions(), e.original().V));
  const EditList chin{{"chin", "projection", 2.0}};
  const EditList chinMore{{"chin", "projection", 3.0}};
  const EditList nose{{"nose_tip", "projection", 1.0}, {"nose_bridge", "height", 1.0}};
  EditTick t = e.tick(chin);
  EXPECT_GT(t.factorMs, 0.0);
  EXPECT_FALSE(t.partitionChanged);
  EXPECT_TRUE(bitIdentical(e.livePositions(), e.apply(chin).V));
  t = e.tick(chinMore);  // same partition: only its rows are rewritten
  EXPECT_EQ(t.factorMs, 0.0);
  EXPECT_TRUE(bitIdentical(e.livePositions(), e.apply(chinMore).V));
  t = e.tick(nose);  // another partition: the chin's rows go back to the original first
  EXPECT_TRUE(t.partitionChanged);
  EXPECT_EQ(t.active.size(), 2u);
  EXPECT_TRUE(bitIdentical(e.livePositions(), e.apply(nose).V));
  // A refused edit (a fold) changes nothing.
  EditState fold = resolve({{"nose_tip", "size", 1.0}});
  bool folds = false;
  for (double p = 4.0; p <= 256.0 && !folds; p *= 2) {
    fold.values["nose_tip"]["size"] = -p;  // beyond the range on purpose (resolve() would clamp it)
    try {
      e.apply(fold);
    } catch (const EditError&) {
      folds = true;
    }
  }
  ASSERT_TRUE(folds) << "no nose tip size folds the mesh";
  const MatX3d before = e.livePositions();
  EXPECT_THROW(e.tick(fold), EditError);
  EXPECT_TRUE(bitIdentical(e.livePositions(), before));
  // The refusal names the fold-free part of the edit: the same sliders scaled towards the identity, which applies.
  try {
    e.apply(fold);
    ADD_FAILURE() << "the folding edit applied";
  } catch (const EditError& err) {
    const double s = err.foldFreeFraction();
    EXPECT_GT(s, 0.0);
    EXPECT_LT(s, 1.0);
    ASSERT_EQ(err.foldFree().size(), 1u);
    EXPECT_EQ(err.foldFree()[0].control, "nose_tip");
    EXPECT_EQ(err.foldFree()[0].slider, "size");
    EXPECT_DOUBLE_EQ(err.foldFree()[0].value, s * fold.value("nose_tip", "size"));
    EXPECT_NE(std::string(err.what()).find("nothing folds up to"), std::string::npos) << err.what();
    EditState ok = fold;
    ok.values["nose_tip"]["size"] = err.foldFree()[0].value;
    EXPECT_NO_THROW(e.apply(ok));
    // ... and it is the limit to 1/1024 of the edit: a little more folds.
    ok.values["nose_tip"]["size"] = (s + 1.0 / 512) * fold.value("nose_tip", "size");
    EXPECT_THROW(e.apply(ok), EditError);
  }
  t = e.tick(EditList{});  // all sliders at zero: the original, bit for bit
  EXPECT_TRUE(bitIdentical(e.livePositions(), e.original().V));
  EXPECT_TRUE(t.active.empty());
}

TEST(Editor, ResponseBasisEqualsADirectSolve) {
  // The per-field responses recombined on a tick vs one solve of the summed core displacement.
  Editor& e = ictEditor();
  const EditOutcome o = e.apply(EditList{{"nose_tip", "rotation", 7.0}, {"nose_tip", "size", 1.0}});
  deform::Deformer direct(e.original(), defaultDeformParams());
  direct.setPartition({o.core, o.band});
  MatX3d core(static_cast<Eigen::Index>(o.core.size()), 3);
  for (std::size_t i = 0; i < o.core.size(); ++i) core.row(static_cast<Eigen::Index>(i)) = o.V.row(o.core[i]) - e.original().V.row(o.core[i]);
  const MatX3d full = direct.apply(core);
  EXPECT_LT((full - o.V).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Editor, GeometrySliderChangesThePartition) {
  Editor& e = ictEditor();
  const EditOutcome small = e.apply(EditList{{"apple_cheeks", "right", 2.0}, {"apple_cheeks", "radius", 9.0}});
  const EditOutcome large = e.apply(EditList{{"apple_cheeks", "right", 2.0}, {"apple_cheeks", "radius", 18.0}});
  EXPECT_GT(large.core.size(), small.core.size());
  EXPECT_GT(large.factorMs, 0.0);
}

TEST(Editor, LeftAndRightMirror) {
  const test_support::FaceFixture& face = faceUnderTest();
  const test_support::FaceFixture mirror = test_support::mirrored(face);
  Editor& e = ictEditor();
  Editor m(mirror.mesh, mirror.landmarks);
  const Eigen::Matrix3d& R = face.landmarks.frame.R;
  const Eigen::Matrix3d& Rm = mirror.landmarks.frame.R;
  for (const auto& [c, right, left] : {std::tuple{"masseter", "right", "left"}, std::tuple{"apple_cheeks", "right", "left"},
                                       std::tuple{"eyes", "right", "left"}}) {
    SCOPED_TRACE(c);
    const double value = moderate(control(c).slider(right));
    const EditOutcome a = e.apply(EditList{{c, right, value}});
    const EditOutcome b = m.apply(EditList{{c, left, value}});
    // Displacements in each mesh's face frame; the mirror flips x. Compared over the vertices either edit moved.
    MatX3d da = (a.V - e.original().V) * R.transpose();
    MatX3d db = (b.V - m.original().V) * Rm.transpose();
    db.col(0) *= -1.0;
    double diff = 0, size = 0;
    int n = 0;
    for (Eigen::Index v = 0; v < da.rows(); ++v) {
      if (da.row(v).isZero(0) && db.row(v).isZero(0)) continue;
      diff += (da.row(v) - db.row(v)).squaredNorm();
      size += da.row(v).squaredNorm();
      ++n;
    }
    ASSERT_GT(n, 0);
    EXPECT_LT(std::sqrt(diff / n), 0.1 * std::sqrt(size / n) + 0.01) << n << " vertices moved";
  }
}

TEST(Editor, AMissingLandmarkDisablesOnlyItsControls) {
  test_support::FaceFixture face = faceUnderTest();
  face.landmarks[pt::kMalarRight].source = landmarks::Source::Missing;
  face.landmarks[pt::kMalarRight].confidence = 0;
  Editor e(face.mesh, face.landmarks);
  for (const ControlStatus& s : e.status()) {
    if (s.control == "apple_cheeks") {
      EXPECT_FALSE(s.available);
      EXPECT_NE(s.reason.find("malar"), std::string::npos) << s.reason;
    } else {
      EXPECT_TRUE(s.available) << s.control << ": " << s.reason;
    }
  }
  EXPECT_THROW(e.apply(EditList{{"apple_cheeks", "left", 1.0}}), EditError);
  EXPECT_GT(meanCoreMove(e, e.apply(EditList{{"chin", "projection", 1.0}})), 0.0);
}

TEST(Editor, NoFaceFrameIsAClearError) {
  test_support::FaceFixture face = faceUnderTest();
  face.landmarks.hasFrame = false;
  EXPECT_THROW(Editor(face.mesh, face.landmarks), InvalidInputError);
}

}  // namespace
}  // namespace facebooth::edit

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (argc > 1) facebooth::edit::g_scanDir = argv[1];
  return RUN_ALL_TESTS();
}
