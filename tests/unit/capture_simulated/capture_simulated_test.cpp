// The simulated booth end to end on a small procedural scene: the real sequencer on the mock chip, the simulated
// projector and cameras following its edges, the scan orchestration and the frame matcher.
#include "facebooth/board/board_config.hpp"
#include "facebooth/capture/scan.hpp"
#include "facebooth/capture/simulated_booth.hpp"
#include "facebooth/simulator/default_rig.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

namespace facebooth::capture {
namespace {

// The default rig at a quarter of its resolution (same geometry), so a scan renders in well under a second.
calib::Rig smallRig() {
  calib::Rig rig = sim::defaultRig();
  auto shrink = [](calib::DeviceModel& d, int f) {
    d.width /= f;
    d.height /= f;
    d.K.row(0) /= f;
    d.K.row(1) /= f;
  };
  for (auto& c : rig.cameras) shrink(c, 4);
  shrink(rig.projector, 4);
  return rig;
}

// A 300 × 300 mm wall facing the rig at 500 mm: every camera sees it lit by the projector.
Mesh wall() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << -150, -150, 500, 150, -150, 500, 150, 150, 500, -150, 150, 500;
  m.F.resize(2, 3);
  m.F << 0, 2, 1, 0, 3, 2;
  m.C = MatX3u8::Constant(4, 3, 200);
  return m;
}

struct Booth {
  calib::Rig rig = smallRig();
  std::shared_ptr<sim::BoothRenderer> renderer;
  sl::PatternSet patterns;
  std::unique_ptr<SimulatedBooth> booth;
  ScanRequest req;

  Booth() {
    sim::SimParams p;
    p.supersampling = 1;
    renderer = std::make_shared<sim::BoothRenderer>(rig, wall(), p);
    sl::PatternParams pp;
    pp.width = rig.projector.width;
    pp.height = rig.projector.height;
    pp.periodPx = 8;
    pp.phaseSteps = 4;
    patterns = sl::grayPhasePatterns(pp);
    booth = std::make_unique<SimulatedBooth>(renderer, patterns);
    req.board = booth->board();
    req.patterns = patterns;
    req.rig = rig;
    for (const auto& c : rig.cameras) req.cameraIds.push_back("sim:" + c.name);
    req.match.latencyNs = booth->cameraParams().latencyNs;
    req.frameTimeout = std::chrono::milliseconds(30000);
    req.source = "test";
  }

  void expectSafeState() const {
    const auto& chip = *booth->chip();
    for (const auto& line : req.board.allLines())
      EXPECT_EQ(chip.level(line.offset), 0) << "line " << line.consumer << " not in the safe state";
  }
};

double meanInCentre(const cv::Mat& img) {
  const cv::Rect r(img.cols / 3, img.rows / 3, img.cols / 3, img.rows / 3);
  return cv::mean(img(r))[0];
}

TEST(SimulatedBooth, BuiltInBoardIsTheShippedMockBoardFile) {
  auto parsed = board::loadBoard(std::string(FACEBOOTH_SOURCE_DIR) + "/firmware/board/boards/mock.json");
  ASSERT_TRUE(parsed.ok()) << parsed.error().what();
  EXPECT_EQ(board::toJson(*parsed), board::toJson(simulatedBoard()));
  EXPECT_EQ(simulatedBoard().cameraTriggers.size(), 3u);
}

TEST(SimulatedBooth, AScanYieldsOneFramePerPatternPerCameraShowingThatPattern) {
  Booth b;
  auto set = scan(b.booth->gpio(), *b.booth, b.req);
  ASSERT_TRUE(set.ok()) << set.error().what();
  ASSERT_EQ(set->cameras.size(), 3u);
  for (const auto& cam : set->cameras) {
    ASSERT_EQ(cam.frames.size(), b.patterns.size()) << cam.name;
    const double white = meanInCentre(cam.frames[0]);
    const double black = meanInCentre(cam.frames[1]);
    EXPECT_GT(white, black + 80) << cam.name << ": the white frame is not brighter than the black one";
    // A Gray bit and its inverse light complementary parts of the wall.
    const cv::Mat& g = cam.frames[6];
    const cv::Mat& gi = cam.frames[7];
    EXPECT_EQ(b.patterns.info[7].kind, sl::PatternKind::GrayInverse);
    cv::Mat sum;
    cv::add(g, gi, sum, cv::noArray(), CV_32F);
    EXPECT_NEAR(meanInCentre(sum), white + black, 0.15 * white) << cam.name;
    ASSERT_FALSE(cam.texture.empty()) << cam.name;
    EXPECT_EQ(cam.texture.type(), CV_8UC3) << "the texture frame comes from the colour sensor";
  }
  // The sequencer's report travels with the set: every frame's trigger time, and the safe state afterwards.
  EXPECT_EQ(set->metadata["sequence"]["frames"].size(), b.patterns.size() + 1);
  EXPECT_TRUE(set->metadata["sequence"]["completed"].get<bool>());
  b.expectSafeState();
}

TEST(SimulatedBooth, AWriteFailureMidScanEndsInTheSafeStateWithAClearError) {
  Booth b;
  b.booth->chip()->failOnEdge(b.req.board.projectorAdvance.offset, 9);
  auto set = scan(b.booth->gpio(), *b.booth, b.req);
  ASSERT_FALSE(set.ok());
  EXPECT_EQ(set.error().code, Errc::Io) << set.error().what();
  b.expectSafeState();
}

TEST(SimulatedBooth, AnAbortStopsTheScanSafely) {
  Booth b;
  std::atomic<bool> abort{false};
  b.req.abort = &abort;
  std::atomic<int> edges{0};
  b.req.progress = [&](std::string_view stage, double) {
    if (stage == "sequence" && ++edges == 20) abort = true;
  };
  auto set = scan(b.booth->gpio(), *b.booth, b.req);
  ASSERT_FALSE(set.ok());
  EXPECT_EQ(set.error().code, Errc::Aborted) << set.error().what();
  b.expectSafeState();
}

TEST(SimulatedBooth, BusyLinesAndMissingCamerasAreNamed) {
  Booth b;
  b.booth->chip()->setBusy(b.req.board.cameraTriggers[1].offset, "another-scanner");
  auto set = scan(b.booth->gpio(), *b.booth, b.req);
  ASSERT_FALSE(set.ok());
  EXPECT_EQ(set.error().code, Errc::Busy);
  EXPECT_NE(set.error().message.find("another-scanner"), std::string::npos) << set.error().message;
  b.booth->chip()->clearFaults();

  b.req.cameraIds[2] = "sim:nowhere";
  set = scan(b.booth->gpio(), *b.booth, b.req);
  ASSERT_FALSE(set.ok());
  EXPECT_EQ(set.error().code, Errc::NotFound);
  EXPECT_NE(set.error().message.find("sim:nowhere"), std::string::npos) << set.error().message;
}

TEST(SimulatedBooth, FramesAreDeterministicForASeed) {
  Booth a, b;
  auto s1 = scan(a.booth->gpio(), *a.booth, a.req);
  auto s2 = scan(b.booth->gpio(), *b.booth, b.req);
  ASSERT_TRUE(s1.ok() && s2.ok());
  for (std::size_t c = 0; c < 3; ++c)
    for (std::size_t f = 0; f < a.patterns.size(); ++f)
      ASSERT_EQ(cv::countNonZero(s1->cameras[c].frames[f] != s2->cameras[c].frames[f]), 0)
          << "camera " << c << " frame " << f;
}

}  // namespace
}  // namespace facebooth::capture
