#include "facebooth/capture/capture_set.hpp"
#include "facebooth/core/error.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace facebooth::capture {
namespace {
namespace fs = std::filesystem;

calib::DeviceModel device(const std::string& name, int w, int h, double tx) {
  calib::DeviceModel d;
  d.name = name;
  d.width = w;
  d.height = h;
  d.K << 100, 0, w / 2.0, 0, 100, h / 2.0, 0, 0, 1;
  d.t = Eigen::Vector3d(tx, 0, 0);
  return d;
}

CaptureSet smallSet() {
  CaptureSet set;
  set.source = "unit test";
  set.rig.projector = device("projector", 64, 40, 50);
  for (auto [name, tx] : {std::pair{"left", 120.0}, {"centre", 0.0}, {"right", -120.0}})
    set.rig.cameras.push_back(device(name, 32, 24, tx));
  sl::PatternParams p;
  p.width = 64;
  p.height = 40;
  p.periodPx = 8;
  p.phaseSteps = 4;
  set.patterns = sl::grayPhasePatterns(p);
  for (const auto& dev : set.rig.cameras) {
    CameraFrames cam;
    cam.name = dev.name;
    for (std::size_t i = 0; i < set.patterns.size(); ++i)
      cam.frames.emplace_back(dev.height, dev.width, CV_8UC1, cv::Scalar(static_cast<int>(i * 7)));
    cam.texture = cv::Mat(dev.height, dev.width, CV_8UC3, cv::Scalar(10, 20, 30));
    set.cameras.push_back(cam);
  }
  set.metadata["seed"] = 42;
  return set;
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("facebooth_capture_test_" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

TEST(CaptureSet, WriteReadRoundTrip) {
  TempDir tmp;
  const CaptureSet set = smallSet();
  const fs::path dir = tmp.path / "scan";
  bool extraCalled = false;
  writeCaptureSet(set, dir, false, [&](const fs::path& staging) {
    extraCalled = true;
    std::ofstream(staging / "extra.txt") << "truth goes here";
  });
  EXPECT_TRUE(extraCalled);
  EXPECT_TRUE(fs::exists(dir / "extra.txt"));
  const CaptureSet back = readCaptureSet(dir);
  EXPECT_EQ(back.source, "unit test");
  EXPECT_EQ(back.metadata["seed"], 42);
  ASSERT_EQ(back.patterns.size(), set.patterns.size());
  for (std::size_t i = 0; i < set.patterns.size(); ++i) {
    EXPECT_EQ(back.patterns.info[i].name, set.patterns.info[i].name);
    EXPECT_EQ(back.patterns.info[i].kind, set.patterns.info[i].kind);
    EXPECT_EQ(cv::countNonZero(back.patterns.images[i] != set.patterns.images[i]), 0);
  }
  ASSERT_EQ(back.cameras.size(), 3u);
  for (std::size_t c = 0; c < 3; ++c) {
    EXPECT_EQ(back.cameras[c].name, set.cameras[c].name);
    for (std::size_t i = 0; i < set.patterns.size(); ++i)
      EXPECT_EQ(cv::countNonZero(back.cameras[c].frames[i] != set.cameras[c].frames[i]), 0);
    EXPECT_EQ(back.cameras[c].texture.at<cv::Vec3b>(0, 0), cv::Vec3b(10, 20, 30));
  }
  EXPECT_NEAR((back.rig.cameras[0].t - set.rig.cameras[0].t).norm(), 0.0, 1e-12);
}

TEST(CaptureSet, RefusesToReplaceWithoutPermissionAndFailedWritesLeaveTheOldSet) {
  TempDir tmp;
  const fs::path dir = tmp.path / "scan";
  writeCaptureSet(smallSet(), dir, false);
  EXPECT_THROW(writeCaptureSet(smallSet(), dir, false), FileError);
  // A write that fails midway (here: in the extra step) leaves the existing set as it was and no staging folder.
  EXPECT_THROW(writeCaptureSet(smallSet(), dir, true, [](const fs::path&) { throw FileError("truth", "disk full"); }),
               FileError);
  EXPECT_NO_THROW(readCaptureSet(dir));
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(tmp.path)) ++entries;
  EXPECT_EQ(entries, 1) << "a staging folder was left behind";
  CaptureSet changed = smallSet();
  changed.source = "second";
  writeCaptureSet(changed, dir, true);
  EXPECT_EQ(readCaptureSet(dir).source, "second");
}

TEST(CaptureSet, InvalidSetsAndDamagedFoldersGiveClearErrors) {
  TempDir tmp;
  CaptureSet bad = smallSet();
  bad.cameras[2].frames.pop_back();
  try {
    writeCaptureSet(bad, tmp.path / "bad", false);
    FAIL() << "a camera with a missing frame was written";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("camera right"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(tmp.path / "bad"));

  const fs::path dir = tmp.path / "scan";
  writeCaptureSet(smallSet(), dir, false);
  fs::remove(dir / "cameras" / "centre" / "03_col_gray_00_inv.png");
  try {
    readCaptureSet(dir);
    FAIL() << "a missing frame was not noticed";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("03_col_gray_00_inv.png: missing"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readCaptureSet(tmp.path / "nothing-here"), FileError);
}

}  // namespace
}  // namespace facebooth::capture
