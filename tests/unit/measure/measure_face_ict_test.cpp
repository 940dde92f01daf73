// measure_face on a real face: the ICT FaceKit neutral head (tests/support's fixture) — every row of the table valid
// and inside adult ranges, a symmetric head's symmetry index, an identity edit changes nothing, a one-sided edit is
// seen where it was made (and only there), and the landmarks follow the edited surface.
#include "facebooth/landmarks/face_frame.hpp"
#include "facebooth/measure/anthropometry.hpp"
#include "facebooth/measure/closest_point.hpp"
#include "facebooth/measure/heat_map.hpp"
#include "facebooth/measure/region_figures.hpp"
#include "facebooth/test_support/face_fixture.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

namespace facebooth::measure {
namespace {

namespace pt = landmarks::pt;

std::map<std::string, Measurement> byName(const std::vector<Measurement>& rows) {
  std::map<std::string, Measurement> m;
  for (const Measurement& r : rows) m[r.name] = r;
  return m;
}

class IctFace : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    face_ = new test_support::FaceFixture(test_support::ictFace());
    table_ = new std::vector<Measurement>(measureFace(face_->mesh, face_->landmarks));
    // FACEBOOTH_PRINT_TABLE=1: the README's table (name, unit, definition, reference, the ICT value).
    if (std::getenv("FACEBOOTH_PRINT_TABLE"))
      for (const Measurement& m : *table_)
        std::printf("| `%s` | %s | %s | %s | %.*f%s |\n", m.name.c_str(), m.unit.c_str(), m.definition.c_str(),
                    m.reference.c_str(), m.unit == "ratio" ? 3 : 1, m.value, m.valid ? "" : " (invalid)");
  }
  static void TearDownTestSuite() {
    delete table_;
    delete face_;
  }
  static test_support::FaceFixture* face_;
  static std::vector<Measurement>* table_;
};
test_support::FaceFixture* IctFace::face_ = nullptr;
std::vector<Measurement>* IctFace::table_ = nullptr;

TEST_F(IctFace, EveryMeasurementIsValidAndInsideAdultRanges) {
  const auto t = byName(*table_);
  // Every row is valid but those on a point the head does not show: its hairline (bald, no colour) is placed from
  // facial proportions, so the upper third and the thirds' ratios are invalid and say why.
  const landmarks::LandmarkSet& set = face_->landmarks;
  const auto guessed = [&](int p) {
    return std::find(set[p].flags.begin(), set[p].flags.end(), "proportions") != set[p].flags.end();
  };
  ASSERT_TRUE(guessed(68)) << "the bald ICT head's hairline is expected from proportions";
  std::set<std::string> invalid;
  for (const Measurement& m : *table_) {
    if (std::any_of(m.points.begin(), m.points.end(), guessed)) {
      EXPECT_FALSE(m.valid) << m.name;
      EXPECT_NE(m.reason.find("placed from facial proportions"), std::string::npos) << m.name << ": " << m.reason;
      invalid.insert(m.name);
    } else {
      EXPECT_TRUE(m.valid) << m.name << ": " << m.reason;
    }
  }
  EXPECT_EQ(invalid, (std::set<std::string>{"facial_third_upper", "facial_third_upper_ratio",
                                            "facial_third_middle_ratio", "facial_third_lower_ratio"}));
  // Adult ranges (Farkas 1994 means ± ~3 SD, wide enough for either sex; the rhinoplasty norms widened).
  const std::map<std::string, std::pair<double, double>> range = {
      {"intercanthal_width", {25, 40}},      {"intercanthal_width_surface", {30, 60}},
      {"palpebral_fissure_width_r", {22, 36}}, {"palpebral_fissure_width_l", {22, 36}},
      {"palpebral_fissure_height_r", {5, 15}}, {"palpebral_fissure_height_l", {5, 15}},
      {"nasal_length", {35, 60}},            {"nasal_length_surface", {35, 65}},
      {"nasal_tip_projection", {14, 35}},    {"goode_ratio", {0.45, 0.75}},
      {"nasofrontal_angle", {105, 160}},     {"nasolabial_angle", {80, 120}},
      {"alar_width", {28, 45}},              {"mouth_width", {40, 60}},
      {"mouth_width_surface", {40, 70}},     {"upper_vermilion_height", {4, 14}},
      {"lower_vermilion_height", {5, 16}},   {"chin_projection", {-30, 5}},
      {"bigonial_width", {75, 125}},         {"facial_third_lower", {50, 80}},
      {"facial_third_middle", {45, 80}},     {"symmetry_rms", {0, 1.5}},
  };
  for (const auto& [name, lohi] : range) {
    ASSERT_TRUE(t.count(name)) << name;
    EXPECT_GE(t.at(name).value, lohi.first) << name;
    EXPECT_LE(t.at(name).value, lohi.second) << name;
  }
  // The same head with its hairline taken as found: the thirds are valid, within the canon's spread, and sum to 1.
  {
    landmarks::LandmarkSet found = set;
    found[68].flags.clear();
    const auto u = byName(measureFace(face_->mesh, found));
    EXPECT_TRUE(u.at("facial_third_upper").valid) << u.at("facial_third_upper").reason;
    EXPECT_GE(u.at("facial_third_upper").value, 40.0);
    EXPECT_LE(u.at("facial_third_upper").value, 80.0);
    for (const char* r : {"facial_third_upper_ratio", "facial_third_middle_ratio", "facial_third_lower_ratio"}) {
      EXPECT_GT(u.at(r).value, 0.25) << r;
      EXPECT_LT(u.at(r).value, 0.42) << r;
    }
    EXPECT_NEAR(u.at("facial_third_upper_ratio").value + u.at("facial_third_middle_ratio").value +
                    u.at("facial_third_lower_ratio").value,
                1.0, 1e-12);
  }
  for (int k = 1; k <= 5; ++k) {
    const double r = t.at("facial_fifth_" + std::to_string(k) + "_ratio").value;
    EXPECT_GT(r, 0.6) << k;
    EXPECT_LT(r, 1.8) << k;
  }
  // Along the surface is never shorter than the straight line.
  EXPECT_GE(t.at("intercanthal_width_surface").value, t.at("intercanthal_width").value);
  EXPECT_GE(t.at("nasal_length_surface").value, t.at("nasal_length").value);
  EXPECT_GE(t.at("mouth_width_surface").value, t.at("mouth_width").value);
}

TEST_F(IctFace, IdentityEditChangesNothingExactly) {
  const Mesh& m = face_->mesh;
  const landmarks::LandmarkSet moved = moveLandmarks(face_->landmarks, m, m.V);
  for (int i = 0; i < landmarks::kPointCount; ++i) EXPECT_EQ(moved[i].rigMm, face_->landmarks[i].rigMm) << i;
  const std::vector<Measurement> after = measureFace(m, moved);
  ASSERT_EQ(after.size(), table_->size());
  for (std::size_t i = 0; i < after.size(); ++i) {
    EXPECT_EQ(after[i].valid, (*table_)[i].valid) << after[i].name;
    if (after[i].valid)
      EXPECT_EQ(after[i].value, (*table_)[i].value) << after[i].name;
    else
      EXPECT_EQ(after[i].reason, (*table_)[i].reason) << after[i].name;
  }
  std::vector<int> all(static_cast<std::size_t>(m.V.rows()));
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const RegionFigures r = regionFigures(m, m.V, all);
  EXPECT_EQ(r.volumeMl, 0.0);
  EXPECT_EQ(r.areaChangeCm2, 0.0);
  EXPECT_EQ(r.maxDisplacementMm, 0.0);
  EXPECT_EQ(normalDisplacement(m, m.V).cwiseAbs().maxCoeff(), 0.0);
}

TEST_F(IctFace, ChinPushedForwardIsMeasuredThereAndOnlyThere) {
  // Every vertex of the chin (face frame: below the lower lip's li 57 - 8 mm, within 25 mm of the midline, in front
  // of the jaw ends) moves 2 mm forward (+z of the face frame), the rest stays.
  const Mesh& m = face_->mesh;
  const landmarks::LandmarkSet& set = face_->landmarks;
  const Eigen::Vector3d li = set.faceMm(pt::kLabialeInferius), me = set.faceMm(pt::kMenton);
  const Eigen::Vector3d forward = set.frame.R.transpose() * Eigen::Vector3d(0, 0, 2.0);  // rig-frame direction
  MatX3d e = m.V;
  std::vector<int> region;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const Eigen::Vector3d f = set.frame.toFace(m.V.row(i).transpose());
    if (f.y() < li.y() - 8 && f.y() > me.y() - 15 && std::abs(f.x()) < 25 && f.z() > me.z() - 25) {
      e.row(i) += forward.transpose();
      region.push_back(static_cast<int>(i));
    }
  }
  ASSERT_GT(region.size(), 100u);
  const landmarks::LandmarkSet moved = moveLandmarks(set, m, e);
  Mesh edited = m;
  edited.V = e;
  const auto before = byName(*table_);
  const auto after = byName(measureFace(edited, moved));
  EXPECT_NEAR(after.at("chin_projection").value - before.at("chin_projection").value, 2.0, 0.05);
  for (const char* unchanged : {"intercanthal_width", "nasal_length", "mouth_width", "alar_width", "nasolabial_angle",
                                "nasofrontal_angle", "palpebral_fissure_width_r"})
    EXPECT_EQ(after.at(unchanged).value, before.at(unchanged).value) << unchanged;
  EXPECT_GT(after.at("symmetry_rms_chin").value, -1.0);  // still measured (a symmetric push stays symmetric)
  EXPECT_NEAR(after.at("symmetry_rms_chin").value, before.at("symmetry_rms_chin").value, 0.3);
  // The region figures: the chin patch translated by 2 mm forward adds volume, its area is unchanged.
  const RegionFigures r = regionFigures(m, e, region);
  EXPECT_GT(r.volumeMl, 0.5);
  EXPECT_NEAR(r.maxDisplacementMm, 2.0, 1e-9);
  EXPECT_NEAR(r.areaChangeCm2, 0.0, 1e-9);
  EXPECT_GT(r.meanNormalDisplacementMm, 0.5);
  RecordProperty("chin_region",
                 std::to_string(r.areaBeforeCm2) + " cm2, " + std::to_string(r.volumeMl) + " ml, mean n " +
                     std::to_string(r.meanNormalDisplacementMm) + " mm, chin_projection +" +
                     std::to_string(after.at("chin_projection").value - before.at("chin_projection").value));
}

TEST_F(IctFace, OneSidedCheekEditRaisesTheSymmetryIndexThere) {
  const Mesh& m = face_->mesh;
  const landmarks::LandmarkSet& set = face_->landmarks;
  const Eigen::Vector3d malar = set.faceMm(pt::kMalarRight);
  const MatX3d n = vertexNormals(m);
  MatX3d e = m.V;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const Eigen::Vector3d f = set.frame.toFace(m.V.row(i).transpose());
    const double d2 = (f - malar).squaredNorm();
    if (d2 < 30 * 30) e.row(i) += 3.0 * std::exp(-d2 / (2 * 10.0 * 10.0)) * n.row(i);  // a 3 mm cheek filler
  }
  Mesh edited = m;
  edited.V = e;
  const auto before = byName(*table_);
  const auto after = byName(measureFace(edited, moveLandmarks(set, m, e)));
  EXPECT_GT(after.at("symmetry_rms_cheeks").value, before.at("symmetry_rms_cheeks").value + 0.3);
  EXPECT_GT(after.at("symmetry_rms").value, before.at("symmetry_rms").value);
  EXPECT_NEAR(after.at("symmetry_rms_forehead").value, before.at("symmetry_rms_forehead").value, 0.05);
  EXPECT_EQ(after.at("mouth_width").value, before.at("mouth_width").value);
  RecordProperty("cheek_symmetry", std::to_string(before.at("symmetry_rms_cheeks").value) + " -> " +
                                       std::to_string(after.at("symmetry_rms_cheeks").value) + " mm, overall " +
                                       std::to_string(after.at("symmetry_rms").value));
}

// dlib's subnasale 33 lies where the upper lip rises steeply into the nose's underside: between noise seeds its 2D
// position slides up or down that corner and the depth its ray meets changes with it. The chin's vertical ends on
// the upper lip below 33, averaged over 3.5 mm of its profile, so chin_projection hardly follows such a slide; a
// vertical through 33 itself followed its depth 2.3-fold at the chin (fran360: SD 0.25 mm over five seeds).
TEST_F(IctFace, TheChinsVerticalDoesNotFollowTheSubnasaleAlongTheNosesCorner) {
  const Mesh& m = face_->mesh;
  const ClosestPointQuery tree(m);
  const double before = byName(*table_).at("chin_projection").value;
  const landmarks::LandmarkSet& set = face_->landmarks;
  const Eigen::Vector3d sn = set.faceMm(pt::kSubnasale);
  for (double dy : {-0.4, 0.4}) {
    landmarks::LandmarkSet slid = set;
    // The surface point seen from the front 0.4 mm above or below 33, on the midline profile.
    const Eigen::Vector3d from = set.frame.toRig(Eigen::Vector3d(sn.x(), sn.y() + dy, sn.z() + 30.0));
    const auto hit = tree.firstHit(from, set.frame.R.transpose() * Eigen::Vector3d(0, 0, -1));
    ASSERT_GE(hit.face, 0);
    slid[pt::kSubnasale].rigMm = hit.point;
    const double depthChange = set.frame.toFace(hit.point).z() - sn.z();
    EXPECT_GT(std::abs(depthChange), 0.1) << "the corner is steep: a slide changes 33's depth";
    landmarks::refitFaceFrame(slid);
    const double after = byName(measureFace(m, slid)).at("chin_projection").value;
    EXPECT_LT(std::abs(after - before), 0.05) << "33 slid " << dy << " mm (depth " << depthChange << " mm)";
    RecordProperty(dy < 0 ? "chin_after_33_down" : "chin_after_33_up",
                   std::to_string(after - before) + " mm for 33's depth " + std::to_string(depthChange) + " mm");
  }
}

TEST_F(IctFace, ScanNoiseMovesTheTableLittle) {
  // The booth's scans are within ~0.15 mm RMS of the truth (measure README): the head with 0.1 mm Gaussian noise
  // along the normals, 5 seeds, landmarks carried onto the noisy surface; the spread of every row is small (the
  // hairline taken as found, so that the thirds are measured too).
  const Mesh& m = face_->mesh;
  landmarks::LandmarkSet set = face_->landmarks;
  set[68].flags.clear();
  const MatX3d n = vertexNormals(m);
  std::vector<std::vector<Measurement>> scans;
  for (int seed = 1; seed <= 5; ++seed) {
    std::mt19937 rng(static_cast<unsigned>(seed));
    std::normal_distribution<double> g(0.0, 0.1);
    Mesh noisy = m;
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) noisy.V.row(i) += g(rng) * n.row(i);
    scans.push_back(measureFace(noisy, moveLandmarks(set, m, noisy.V)));
  }
  const std::vector<Measurement> spread = measurementSpread(scans);
  for (const Measurement& r : spread) {
    ASSERT_TRUE(r.valid) << r.name << ": " << r.reason;
    const double bound = r.unit == "deg" ? 1.5 : (r.unit == "ratio" ? 0.01 : 0.3);
    EXPECT_LE(r.uncertainty, bound) << r.name;
    if (std::getenv("FACEBOOTH_PRINT_TABLE"))
      std::printf("spread %s %.4f %s\n", r.name.c_str(), r.uncertainty, r.unit.c_str());
  }
}

// The booth's cameras at face height see little of the nose's underside: on fran_cut's scans it ends 3 mm ahead of
// the subnasale, a hole up to the tip's lower front. The columella tangent touches the underside from below where it
// is lowest seen from sn; with the underside cut away from 3 mm ahead of sn to 3 mm short of the tip, it touches the
// hole's front edge instead, 2.1° off. (A line fitted to what is left of the underside, the definition before, turned
// by 18.6° here and by 11° on fran_cut's scan against its truth.)
// The head without the triangles for which cut(centroid, normal) holds (face frame): geometry only, the head's
// per-corner texture table would no longer match the faces. `removed` counts them.
template <class Cut>
Mesh withHole(const Mesh& m, const landmarks::LandmarkSet& set, Cut cut, int& removed) {
  Mesh out;
  out.V = m.V;
  std::vector<Eigen::Vector3i> kept;
  removed = 0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    Eigen::Vector3d v[3];
    for (int k = 0; k < 3; ++k) v[k] = set.frame.toFace(m.V.row(m.F(f, k)).transpose());
    const Eigen::Vector3d c = (v[0] + v[1] + v[2]) / 3.0, n = (v[1] - v[0]).cross(v[2] - v[0]).normalized();
    if (cut(c, n)) {
      ++removed;
      continue;
    }
    kept.push_back(m.F.row(f).transpose());
  }
  out.F.resize(static_cast<Eigen::Index>(kept.size()), 3);
  for (std::size_t k = 0; k < kept.size(); ++k) out.F.row(static_cast<Eigen::Index>(k)) = kept[k].transpose();
  return out;
}

TEST_F(IctFace, TheNasolabialAngleSurvivesAHoleUnderTheNose) {
  const landmarks::LandmarkSet& set = face_->landmarks;
  const Eigen::Vector3d sn = set.faceMm(pt::kSubnasale), prn = set.faceMm(pt::kPronasale);
  const double depth = prn.z() - sn.z();
  ASSERT_GT(depth, 10.0);
  int removed = 0;
  const Mesh cut = withHole(
      face_->mesh, set,
      [&](const Eigen::Vector3d& c, const Eigen::Vector3d& n) {
        return std::abs(c.x()) < 10 && c.y() > sn.y() - 3 && c.y() < prn.y() && c.z() > sn.z() + 3 &&
               c.z() < prn.z() - 3 && n.y() < -0.3;
      },
      removed);
  ASSERT_GT(removed, 20);
  const Measurement whole = byName(*table_).at("nasolabial_angle");
  const Measurement holed = byName(measureFace(cut, set)).at("nasolabial_angle");
  ASSERT_TRUE(whole.valid) << whole.reason;
  ASSERT_TRUE(holed.valid) << holed.reason;
  EXPECT_NEAR(holed.value, whole.value, 2.5);
}

// A hole beside one ala (the booth's scans have them: fran_cut's right side on 4 noise seeds of 5) may hide that
// side's alar groove: alar_width is invalid and says which side, and Goode's tip projection takes the alar crease from
// the other side alone. On this near-symmetric head either side alone gives the same projection as both, which also
// checks that each side reads its groove's depth on its own side of the ala (the right side once read it 2 x the
// offset medial of the groove, on the nose: Lee's right groove 4 mm in front of the face plane, the left 11 mm behind).
TEST_F(IctFace, AHoleBesideOneAlaLeavesTheTipProjectionToTheOtherSide) {
  const landmarks::LandmarkSet& set = face_->landmarks;
  const auto whole = byName(*table_);
  ASSERT_TRUE(whole.at("nasal_tip_projection").valid) << whole.at("nasal_tip_projection").reason;
  ASSERT_TRUE(whole.at("alar_width").valid) << whole.at("alar_width").reason;
  const double yLevel = 0.5 * (set.faceMm(pt::kSubalareRight).y() + set.faceMm(pt::kSubalareLeft).y()) + 2.0;
  for (const auto& [base, side, sign] :
       {std::tuple{pt::kSubalareRight, "right", -1.0}, std::tuple{pt::kSubalareLeft, "left", 1.0}}) {
    SCOPED_TRACE(side);
    const double x0 = set.faceMm(base).x();
    int removed = 0;
    const Mesh cut = withHole(
        face_->mesh, set,
        [&](const Eigen::Vector3d& c, const Eigen::Vector3d&) {
          const double out = sign * (c.x() - x0);  // lateral of the alar base
          // The hole, and the head behind the face (a scan has no back: the rays through the hole must meet nothing).
          return (out > 3.0 && out < 6.0 && std::abs(c.y() - yLevel) < 4.0) || c.z() < -30.0;
        },
        removed);
    ASSERT_GT(removed, 5);
    const auto t = byName(measureFace(cut, set));
    EXPECT_FALSE(t.at("alar_width").valid);
    EXPECT_NE(t.at("alar_width").reason.find(std::string("beside the ") + side + " ala"), std::string::npos)
        << t.at("alar_width").reason;
    ASSERT_TRUE(t.at("nasal_tip_projection").valid) << t.at("nasal_tip_projection").reason;
    EXPECT_NEAR(t.at("nasal_tip_projection").value, whole.at("nasal_tip_projection").value, 0.5);
    ASSERT_TRUE(t.at("goode_ratio").valid);
    EXPECT_NEAR(t.at("goode_ratio").value, whole.at("goode_ratio").value, 0.015);
  }
}

TEST_F(IctFace, MissingLandmarksMakeTheirRowsInvalidWithAReason) {
  landmarks::LandmarkSet set = face_->landmarks;
  set[pt::kSubnasale].source = landmarks::Source::Missing;
  const auto t = byName(measureFace(face_->mesh, set));
  EXPECT_FALSE(t.at("nasolabial_angle").valid);
  EXPECT_NE(t.at("nasolabial_angle").reason.find("subnasale"), std::string::npos) << t.at("nasolabial_angle").reason;
  EXPECT_TRUE(std::isnan(t.at("nasolabial_angle").value));
  EXPECT_FALSE(t.at("facial_third_lower").valid);
  EXPECT_TRUE(t.at("intercanthal_width").valid);
  EXPECT_TRUE(t.at("mouth_width").valid);
}

// An earlobe placed from proportions (the ear not in view) costs its outer fifth and that fifth's ratio only; the
// other ratios still divide by the eyes' widths.
TEST_F(IctFace, AnEarlobeFromProportionsCostsOnlyItsOuterFifth) {
  landmarks::LandmarkSet set = face_->landmarks;
  set[pt::kEarlobeRight].flags = {"ear-not-found", "proportions"};
  const auto t = byName(measureFace(face_->mesh, set));
  for (const char* r : {"facial_fifth_1", "facial_fifth_1_ratio"}) {
    EXPECT_FALSE(t.at(r).valid) << r;
    EXPECT_NE(t.at(r).reason.find("earlobe_r (71) is not on this scan (placed from facial proportions)"),
              std::string::npos)
        << t.at(r).reason;
  }
  for (const char* r : {"facial_fifth_2_ratio", "facial_fifth_3_ratio", "facial_fifth_4_ratio", "facial_fifth_5",
                        "facial_fifth_5_ratio"})
    EXPECT_TRUE(t.at(r).valid) << r << ": " << t.at(r).reason;
}

// The landmark term of the ±: σ_j = 0.5 mm × (1/c_j − 1) per axis, propagated through each row. A straight distance
// between two points of SD σ has SD sqrt(2)·σ whatever its direction; certain points (c = 1) give exactly 0; a row
// that does not use the doubted points is unchanged; the symmetry rows have none.
TEST_F(IctFace, LandmarkConfidencesBecomeTheRowsLandmarkUncertainty) {
  EXPECT_DOUBLE_EQ(landmarkSdMm(1.0), 0.0);
  EXPECT_DOUBLE_EQ(landmarkSdMm(0.5), 0.5);
  EXPECT_NEAR(landmarkSdMm(0.4), 0.75, 1e-12);
  EXPECT_TRUE(std::isinf(landmarkSdMm(0.0)));
  EXPECT_DOUBLE_EQ(landmarkSdMm(0.5, 2.0), 2.0);

  landmarks::LandmarkSet set = face_->landmarks;
  for (int i = 0; i < landmarks::kPointCount; ++i)
    if (set[i].usable()) set[i].confidence = 1.0;
  const auto certain = byName(measureFace(face_->mesh, set));
  for (const char* r : {"intercanthal_width", "mouth_width", "nasal_length", "nasofrontal_angle", "facial_fifth_3_ratio"})
    EXPECT_EQ(certain.at(r).landmarkUncertainty, 0.0) << r;
  EXPECT_TRUE(std::isnan(certain.at("symmetry_rms").landmarkUncertainty));

  set[pt::kEndocanthionRight].confidence = 0.5;  // σ = 0.5 mm
  set[pt::kEndocanthionLeft].confidence = 0.5;
  const auto doubted = byName(measureFace(face_->mesh, set));
  EXPECT_NEAR(doubted.at("intercanthal_width").landmarkUncertainty, std::sqrt(2.0) * 0.5, 1e-3);
  EXPECT_NEAR(doubted.at("palpebral_fissure_width_r").landmarkUncertainty, 0.5, 1e-3);  // 36 certain, 39 doubted
  EXPECT_GT(doubted.at("intercanthal_width_surface").landmarkUncertainty, 0.4);
  EXPECT_EQ(doubted.at("mouth_width").landmarkUncertainty, 0.0);
  EXPECT_EQ(doubted.at("intercanthal_width").value, certain.at("intercanthal_width").value);  // the value is not moved
  // A ratio: the middle fifth over the mean eye width, both carrying the doubted corners.
  EXPECT_GT(doubted.at("facial_fifth_3_ratio").landmarkUncertainty, 0.01);
  // Off: NaN everywhere.
  MeasureOptions off;
  off.landmarkUncertainty = false;
  EXPECT_TRUE(std::isnan(byName(measureFace(face_->mesh, set, off)).at("intercanthal_width").landmarkUncertainty));
}

}  // namespace
}  // namespace facebooth::measure
