// The reconstruction pipeline on small renders of the simulated booth (cameras at half resolution, so a capture
// renders in seconds): accuracy against the simulator's truth, the report, the scan folder, and every kind of bad
// capture the issue names (black frames, saturation, no face, a calibration that does not fit, missing frames,
// head motion).
#include "facebooth/reconstruct/reconstruct.hpp"
#include "facebooth/core/error.hpp"
#include "facebooth/fusion/mesh_cleanup.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/landmarks/dlib_detector.hpp"
#include "facebooth/landmarks/points.hpp"
#include "facebooth/measure/surface_comparison.hpp"
#include "facebooth/simulator/booth_renderer.hpp"
#include "facebooth/simulator/default_rig.hpp"
#include "facebooth/simulator/placement.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

namespace facebooth::reconstruct {
namespace {

namespace fs = std::filesystem;

// The default rig with its cameras at 1/f of their resolution (same geometry); the projector as built.
calib::Rig smallRig(int f) {
  calib::Rig rig = sim::defaultRig();
  for (auto& c : rig.cameras) {
    c.width /= f;
    c.height /= f;
    c.K.row(0) /= f;
    c.K.row(1) /= f;
  }
  return rig;
}
calib::Rig halfRig() { return smallRig(2); }

Mesh seatedLee() {
  io::ReadOptions ro;
  ro.units = io::Units::Auto;
  return sim::placeAtSeat(io::readMesh(fs::path(FACEBOOTH_DATA_DIR) / "scans/lee_perry_smith/LeePerrySmith.obj", ro),
                          sim::SeatParams{});
}

// Renders a capture set of `scene` through `rig` (one thread per camera, as the booth's cameras run in parallel).
capture::CaptureSet render(const calib::Rig& rig, const Mesh& scene, const sim::SimParams& sp) {
  sl::PatternParams pp;
  pp.width = rig.projector.width;
  pp.height = rig.projector.height;
  capture::CaptureSet set;
  set.source = "reconstruct_test";
  set.rig = rig;
  set.patterns = sl::grayPhasePatterns(pp);
  const sim::BoothRenderer renderer(rig, scene, sp);
  set.cameras.resize(rig.cameras.size());
  std::vector<std::thread> threads;
  for (std::size_t c = 0; c < rig.cameras.size(); ++c)
    threads.emplace_back([&, c] {
      auto& cam = set.cameras[c];
      cam.name = rig.cameras[c].name;
      for (std::size_t i = 0; i < set.patterns.size(); ++i)
        cam.frames.push_back(renderer.renderPattern(int(c), set.patterns.images[i], int(i)));
      cam.texture = renderer.renderTexture(int(c), int(set.patterns.size()));
    });
  for (auto& t : threads) t.join();
  return set;
}

sim::SimParams defaults() {
  sim::SimParams sp;
  sp.seed = 7;
  sp.supersampling = 2;  // half-resolution pixels cover 4x the area: 2x2 rays keep the render quick
  return sp;
}

ReconstructParams smallParams() {
  ReconstructParams p;
  p.surface.targetVertices = 40000;
  p.texture.atlasSize = 2048;
  p.minPointsPerScan = 5000;
  return p;
}

// One rendered head and its reconstruction, shared by the suite (rendering is the slow part).
struct Lee : ::testing::Test {
  struct Data {
    Mesh truth;
    capture::CaptureSet set;
    Scan scan;
  };
  static inline Data* data = nullptr;
  static void SetUpTestSuite() {
    data = new Data;
    data->truth = seatedLee();
    data->set = render(halfRig(), data->truth, defaults());
    Reconstructor recon(data->set.rig, smallParams());
    recon.setLandmarkDetector(std::make_shared<landmarks::DlibFaceDetector>());
    data->scan = recon(data->set);
  }
  static void TearDownTestSuite() {
    delete data;
    data = nullptr;
  }
};

TEST_F(Lee, FaceMatchesTheTruth) {
  const Scan& scan = data->scan;
  validate(scan.mesh);
  const measure::SurfaceComparison c = measure::compareSurfaces(data->truth, scan.mesh);
  std::printf("half-resolution Lee: face RMS %.3f mm, p95 %.3f mm, max %.3f mm, completeness %.4f, %zu vertices\n",
              c.rmsMm, c.p95Mm, c.maxMm, c.completeness, scan.report.vertices);
  // Loose bounds at half resolution (the full-resolution figures are the benchmark's): a wrong stage gives mm.
  EXPECT_LT(c.rmsMm, 0.25);
  EXPECT_LT(c.p95Mm, 0.6);
  EXPECT_GT(c.completeness, 0.95);
  EXPECT_GT(scan.report.vertices, 20000u);
  EXPECT_LT(scan.report.vertices, 80000u);
}

TEST_F(Lee, ReportNamesEveryStageAndAStillHeadHasNoWarnings) {
  const ReconstructReport& r = data->scan.report;
  ASSERT_EQ(r.views.size(), 3u);
  for (const auto& v : r.views) {
    EXPECT_GT(v.points, 20000u) << v.name;
    EXPECT_GT(v.medianModulation, 5.0) << v.name;
    if (v.name != "centre") {
      EXPECT_TRUE(v.registered) << v.name;
      // The capture's calibration is the simulator's truth: ICP has next to nothing to correct.
      EXPECT_LT(v.icp.translationMm, 0.2) << v.name;
      EXPECT_LT(v.icp.rotationDeg, 0.05) << v.name;
    }
  }
  for (const auto& w : r.warnings) ADD_FAILURE() << w.code << " " << w.camera << ": " << w.message;
  EXPECT_GT(r.coverage, 0.95);
  EXPECT_GT(r.totalMs, 0.0);
  const nlohmann::json j = toJson(r);
  for (const char* key : {"decode", "triangulate", "register", "surface", "texture", "total"})
    EXPECT_TRUE(j["timings_ms"].contains(key)) << key;
  EXPECT_EQ(j["views"].size(), 3u);
  EXPECT_EQ(j["mesh"]["vertices"].get<std::size_t>(), r.vertices);
  EXPECT_TRUE(j["quality"]["ok"].get<bool>());
}

TEST_F(Lee, ScanFolderIsWrittenWholeAndReadsBack) {
  const fs::path dir = fs::temp_directory_path() / ("facebooth_scan_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  writeScan(data->scan, dir, false);
  for (const char* f : {"mesh.ply", "texture.png", "report.json", "rig.json", "views/left.png", "views/centre.png",
                        "views/right.png"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  const ScanFolder back = readScanFolder(dir);
  EXPECT_TRUE(back.mesh.hasUV());
  EXPECT_TRUE(back.mesh.hasColors());
  EXPECT_TRUE(back.mesh.hasTexture());
  EXPECT_EQ(back.mesh.textureName, "texture.png");
  // The same surface: vertices (float precision), faces and UV seams as in memory.
  ASSERT_EQ(back.mesh.vertexCount(), data->scan.mesh.vertexCount());
  EXPECT_EQ(back.mesh.F, data->scan.mesh.F);
  EXPECT_LE((back.mesh.V - data->scan.mesh.V).cwiseAbs().maxCoeff(), 1e-3);
  ASSERT_EQ(back.rig.cameras.size(), 3u);
  EXPECT_LE((back.rig.cameras[0].K - data->scan.rig.cameras[0].K).cwiseAbs().maxCoeff(), 1e-9);
  ASSERT_EQ(back.views.size(), 3u);
  EXPECT_EQ(back.views[1].name, "centre");
  EXPECT_EQ(cv::norm(back.views[1].image, data->scan.views[1].image, cv::NORM_INF), 0.0);
  EXPECT_EQ(back.report["format"], "facebooth-scan-report");
  ASSERT_TRUE(back.landmarks.has_value());
  ASSERT_TRUE(data->scan.landmarks.has_value());
  for (int i = 0; i < landmarks::kPointCount; ++i) {
    EXPECT_EQ((*back.landmarks)[i].source, (*data->scan.landmarks)[i].source) << i;
    if ((*back.landmarks)[i].usable()) {
      EXPECT_LE(((*back.landmarks)[i].rigMm - (*data->scan.landmarks)[i].rigMm).norm(), 1e-9) << i;
    }
  }
  EXPECT_THROW(writeScan(data->scan, dir, false), FileError);  // never replaced silently
  // An incomplete folder is named as such.
  fs::remove(dir / "rig.json");
  try {
    (void)readScanFolder(dir);
    ADD_FAILURE() << "an incomplete scan folder was read";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("rig.json is missing"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

// ---------------------------------------------------------------------------------- landmarks

TEST_F(Lee, LandmarksAreFoundOnTheScanInTheFaceFrame) {
  ASSERT_TRUE(data->scan.landmarks.has_value()) << "no landmarks (see the report's warnings)";
  const landmarks::LandmarkSet& lm = *data->scan.landmarks;
  ASSERT_TRUE(lm.hasFrame);
  int usable = 0;
  for (const auto& p : lm.points) usable += p.usable() ? 1 : 0;
  EXPECT_GE(usable, landmarks::kPointCount - 2);  // Lee's eyes are closed: still found (flagged, not failed)
  EXPECT_GT(data->scan.report.landmarksMs, 0.0);
  // Detected points lie on the true surface (the scan is within a tenth of a millimetre of it).
  const measure::ClosestPointQuery truth(data->truth);
  for (int i : {landmarks::pt::kNasion, landmarks::pt::kPronasale, landmarks::pt::kSubnasale,
                landmarks::pt::kEndocanthionRight, landmarks::pt::kCheilionLeft})
    EXPECT_LT(truth.closest(lm[i].rigMm).distance, 0.5) << landmarks::pointInfo(i).name;
  // The face frame as defined: origin at the nasion, the nose tip out (+z) and below (-y), the subject's left at +x.
  EXPECT_LT(lm.faceMm(landmarks::pt::kNasion).norm(), 1.0);
  EXPECT_GT(lm.faceMm(landmarks::pt::kPronasale).z(), 10.0);
  EXPECT_LT(lm.faceMm(landmarks::pt::kPronasale).y(), -25.0);
  EXPECT_GT(lm.faceMm(landmarks::pt::kExocanthionLeft).x(), 25.0);
  EXPECT_LT(lm.faceMm(landmarks::pt::kExocanthionRight).x(), -25.0);
  EXPECT_GT(lm.faceMm(landmarks::pt::kHairlineCentre).y(), 20.0);  // above the nasion
  EXPECT_LT(lm.faceMm(landmarks::pt::kSubmental).y(), lm.faceMm(landmarks::pt::kLabialeInferius).y());
}

// The landmarks are lifted onto a copy of the scan whose outer border is smoothed: the border's wiggle (its mean
// second difference from vertex to vertex) falls by over 30 % (0.78 -> 0.48 mm here: where a border triangle would
// lose half its area its vertices move less), only vertices within three rings of it move, by less than 1.5 mm, and
// nothing else of the mesh changes; 0 iterations is the scan itself.
TEST_F(Lee, TheLandmarksAreLiftedOntoTheScanWithItsOuterBorderSmoothed) {
  const Mesh& scan = data->scan.mesh;
  LandmarkStageParams off;
  off.borderSmoothIterations = 0;
  EXPECT_TRUE(landmarkSurface(scan, off).V == scan.V);
  const Mesh surface = landmarkSurface(scan);
  ASSERT_EQ(surface.V.rows(), scan.V.rows());
  EXPECT_TRUE(surface.F == scan.F);
  EXPECT_TRUE(surface.TC == scan.TC);
  EXPECT_TRUE(surface.FTC == scan.FTC);
  auto loops = fusion::boundaryLoops(scan);
  ASSERT_FALSE(loops.empty());
  const std::vector<int>& border =
      *std::max_element(loops.begin(), loops.end(), [](const auto& a, const auto& b) { return a.size() < b.size(); });
  auto wiggle = [&border](const Mesh& m) {
    double sum = 0;
    const std::size_t n = border.size();
    for (std::size_t i = 0; i < n; ++i)
      sum += (m.V.row(border[(i + n - 1) % n]) - 2.0 * m.V.row(border[i]) + m.V.row(border[(i + 1) % n])).norm();
    return sum / double(n);
  };
  const double before = wiggle(scan), after = wiggle(surface);
  std::printf("outer border: %zu vertices, mean second difference %.3f -> %.3f mm\n", border.size(), before, after);
  EXPECT_LT(after, 0.7 * before);
  // Which vertices moved: only those within three edges of the border.
  std::vector<int> ring(static_cast<std::size_t>(scan.V.rows()), -1);
  for (int v : border) ring[static_cast<std::size_t>(v)] = 0;
  for (int r = 1; r <= 3; ++r)
    for (Eigen::Index f = 0; f < scan.F.rows(); ++f)
      for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j)
          if (ring[static_cast<std::size_t>(scan.F(f, k))] == r - 1 && ring[static_cast<std::size_t>(scan.F(f, j))] < 0)
            ring[static_cast<std::size_t>(scan.F(f, j))] = r;
  int moved = 0;
  double most = 0;
  for (Eigen::Index v = 0; v < scan.V.rows(); ++v) {
    const double d = (surface.V.row(v) - scan.V.row(v)).norm();
    if (d == 0) continue;
    ++moved;
    most = std::max(most, d);
    EXPECT_GE(ring[static_cast<std::size_t>(v)], 0) << "vertex " << v << " moved " << d << " mm, far from the border";
  }
  std::vector<double> onBorder;
  for (int v : border) onBorder.push_back((surface.V.row(v) - scan.V.row(v)).norm());
  std::nth_element(onBorder.begin(), onBorder.begin() + std::ptrdiff_t(onBorder.size() / 2), onBorder.end());
  std::printf("moved %d vertices, the border's by %.3f mm (median), any by %.3f mm at most\n", moved,
              onBorder[onBorder.size() / 2], most);
  EXPECT_GT(moved, static_cast<int>(border.size()) / 2);
  EXPECT_LT(most, 1.5);
}

// A detector that never finds a face (a covered camera, or no one in the seat).
struct NoFace final : landmarks::FaceDetector2D {
  std::vector<landmarks::FaceDetection2D> detect(const cv::Mat&) const override { return {}; }
  std::optional<landmarks::FaceDetection2D> predictInBox(const cv::Mat&, const cv::Rect2d&) const override {
    return std::nullopt;
  }
};

TEST_F(Lee, NoFaceForTheLandmarksIsNamed) {
  try {
    (void)locateLandmarks(data->scan.mesh, data->scan.rig, data->scan.views, NoFace{});
    ADD_FAILURE() << "landmarks without a face";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("no face"), std::string::npos) << e.what();
  }
}

TEST_F(Lee, ManualCorrectionsSurviveARecompute) {
  ASSERT_TRUE(data->scan.landmarks.has_value());
  landmarks::LandmarkSet previous = *data->scan.landmarks;
  const Eigen::Vector3d moved = previous[landmarks::pt::kEarlobeLeft].rigMm + Eigen::Vector3d(0, 2, 0);
  previous[landmarks::pt::kEarlobeLeft].rigMm = moved;
  previous[landmarks::pt::kEarlobeLeft].source = landmarks::Source::Manual;
  previous[landmarks::pt::kEarlobeLeft].confidence = 1;
  landmarks::LandmarkSet again = *data->scan.landmarks;
  const std::vector<std::string> kept = keepManualPoints(previous, again);
  ASSERT_EQ(kept, std::vector<std::string>{"earlobe_l"});
  EXPECT_EQ(again[landmarks::pt::kEarlobeLeft].source, landmarks::Source::Manual);
  EXPECT_EQ(again[landmarks::pt::kEarlobeLeft].rigMm, moved);
  EXPECT_EQ(again[landmarks::pt::kNasion].rigMm, (*data->scan.landmarks)[landmarks::pt::kNasion].rigMm);
}

// ---------------------------------------------------------------------------------- bad captures

TEST_F(Lee, BlackFramesMeanTheProjectorFailed) {
  capture::CaptureSet set = data->set;
  for (auto& cam : set.cameras)
    for (auto& f : cam.frames) f = cam.frames[1].clone();  // every pattern frame as dark as the black frame
  try {
    reconstruct(set, smallParams());
    ADD_FAILURE() << "no error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("projector"), std::string::npos) << e.what();
  }
}

TEST_F(Lee, CalibrationThatDoesNotFitIsNamed) {
  capture::CaptureSet set = data->set;
  set.rig = sim::defaultRig();  // full-resolution calibration for half-resolution frames
  try {
    reconstruct(set, smallParams());
    ADD_FAILURE() << "no error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit"), std::string::npos) << e.what();
  }
}

TEST_F(Lee, MissingFrameIsAnError) {
  capture::CaptureSet set = data->set;
  set.cameras[2].frames.pop_back();
  EXPECT_THROW(reconstruct(set, smallParams()), InvalidInputError);
}

TEST_F(Lee, WrongExtrinsicsAreFlaggedByTheRegistration) {
  capture::CaptureSet set = data->set;
  // The left camera's calibration off by 1.5 mm and 0.4° (a knocked camera): ICP corrects it and says so.
  calib::DeviceModel& left = set.rig.cameras[calib::kLeftCamera];
  left.t += Eigen::Vector3d(1.5, 0.0, 0.0);
  left.R = Eigen::AngleAxisd(0.4 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix() * left.R;
  const Scan scan = reconstruct(set, smallParams());
  bool flagged = false;
  for (const auto& w : scan.report.warnings) flagged |= (w.code == "icp-correction" && w.camera == "left");
  EXPECT_TRUE(flagged);
  const measure::SurfaceComparison c = measure::compareSurfaces(data->truth, scan.mesh);
  EXPECT_LT(c.rmsMm, 0.35) << "the registration should have repaired most of the error";
}

TEST(ReconstructBadCapture, NoFaceInViewIsAnError) {
  // Only the backdrop: a wall far behind the working volume.
  Mesh wall;
  wall.V.resize(4, 3);
  wall.V << -600, -600, 1100, 600, -600, 1100, 600, 600, 1100, -600, 600, 1100;
  wall.F.resize(2, 3);
  wall.F << 0, 2, 1, 0, 3, 2;
  wall.C = MatX3u8::Constant(4, 3, 200);
  const calib::Rig rig = smallRig(4);  // quarter resolution: nothing to see anyway
  sim::SimParams sp = defaults();
  sp.supersampling = 1;
  const capture::CaptureSet set = render(rig, wall, sp);
  try {
    reconstruct(set, smallParams());
    ADD_FAILURE() << "no error";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("face"), std::string::npos) << e.what();
  }
}

// 3x the full well for white skin: the highlights clip at the fringe peaks and are read from the other phase steps
// (fitClippedPhase); 12x: most steps clip, the pixels are Saturated and the report says so. Either way, what is
// triangulated is right: no spikes.
TEST(ReconstructBadCapture, OverexposedCaptureIsReadOrFlaggedNotSpiky) {
  const Mesh truth = seatedLee();
  for (double electrons : {30000.0, 120000.0}) {
    SCOPED_TRACE(electrons);
    sim::SimParams sp = defaults();
    sp.autoExposure = false;
    sp.exposureElectrons = electrons;
    const capture::CaptureSet set = render(halfRig(), truth, sp);
    const Scan scan = reconstruct(set, smallParams());
    bool flagged = false;
    for (const auto& w : scan.report.warnings) flagged |= w.code == "saturated";
    int fitted = 0, saturated = 0;
    for (const auto& v : scan.report.views) {
      fitted += v.clippedFitPixels;
      saturated += v.subjectCounts[static_cast<std::size_t>(sl::PixelStatus::Saturated)];
    }
    std::printf("exposure %.0f e-: %d pixels read from their unclipped steps, %d saturated, warning %d\n", electrons,
                fitted, saturated, flagged ? 1 : 0);
    if (electrons < 50000) {
      EXPECT_GT(fitted, 1000);
      EXPECT_FALSE(flagged);
    } else {
      EXPECT_TRUE(flagged);
    }
    const measure::SurfaceComparison c = measure::compareSurfaces(truth, scan.mesh);
    EXPECT_LT(c.p95Mm, 1.0);
  }
}

// A head moving during the patterns (0.15 mm / 0.08° per frame at most): the surface blurs, it does not tear.
// (The report does not yet detect motion reliably: see the README's quality section.)
TEST(ReconstructBadCapture, MovingHeadGetsWorseSmoothly) {
  sim::SimParams sp = defaults();
  sp.headMotion = true;  // every frame re-casts the moved head: one ray per pixel keeps this quick
  sp.supersampling = 1;
  sp.motionStepMm = 0.15;
  sp.motionStepDeg = 0.08;
  const Mesh truth = seatedLee();
  const capture::CaptureSet set = render(halfRig(), truth, sp);
  const Scan scan = reconstruct(set, smallParams());
  const measure::SurfaceComparison c = measure::compareSurfaces(truth, scan.mesh);
  std::printf("moving head: face RMS %.3f mm, p95 %.3f mm, max %.3f mm, completeness %.4f\n", c.rmsMm, c.p95Mm, c.maxMm,
              c.completeness);
  EXPECT_LT(c.p95Mm, 3.0) << "motion must blur the surface";
  EXPECT_LT(c.maxMm, 10.0) << "motion must not throw spikes";
  EXPECT_GT(c.completeness, 0.8);
}

}  // namespace
}  // namespace facebooth::reconstruct
