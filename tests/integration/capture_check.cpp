// Checks a capture folder written by `facebooth simulate` as a booth technician would look at it: complete,
// readable, the face in every camera's view, lit by the projector, a colour texture frame, the truth in front of
// the rig. Usage: capture_check CAPTURE_DIR (GoogleTest flags may follow).
#include "facebooth/calibration/rig.hpp"
#include "facebooth/capture/capture_set.hpp"
#include "facebooth/io/mesh_io.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <iostream>

namespace {
std::filesystem::path g_dir;

using namespace facebooth;

double percentile(cv::Mat m, double p) {
  m = m.reshape(1, 1).clone();
  std::vector<float> v(m.begin<float>(), m.end<float>());
  std::nth_element(v.begin(), v.begin() + static_cast<long>(p * (v.size() - 1)), v.end());
  return v[static_cast<std::size_t>(p * (v.size() - 1))];
}

class Capture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { set_ = new capture::CaptureSet(capture::readCaptureSet(g_dir)); }
  static void TearDownTestSuite() { delete set_; }
  static capture::CaptureSet* set_;
};
capture::CaptureSet* Capture::set_ = nullptr;

TEST_F(Capture, HasEveryFrameOfEveryCamera) {
  ASSERT_EQ(set_->cameras.size(), 3u);
  EXPECT_EQ(set_->source, "simulated booth");
  for (const auto& cam : set_->cameras) {
    EXPECT_EQ(cam.frames.size(), set_->patterns.size()) << cam.name;
    ASSERT_FALSE(cam.texture.empty()) << cam.name;
  }
  EXPECT_TRUE(set_->metadata["sequence"]["completed"].get<bool>());
  EXPECT_EQ(set_->metadata["sequence"]["frames"].size(), set_->patterns.size() + 1);
}

TEST_F(Capture, TheProjectorLightsTheFaceInEveryCamera) {
  for (const auto& cam : set_->cameras) {
    cv::Mat white, black, diff;
    cam.frames[0].convertTo(white, CV_32F);
    cam.frames[1].convertTo(black, CV_32F);
    ASSERT_EQ(set_->patterns.info[0].kind, sl::PatternKind::White);
    ASSERT_EQ(set_->patterns.info[1].kind, sl::PatternKind::Black);
    diff = white - black;
    // At least a twentieth of the image is face lit well above the noise (read noise σ ≈ 4 levels; fran's albedo
    // is dark), and the black frame is dark (ambient only).
    EXPECT_GT(percentile(diff, 0.95), 30.0) << cam.name;
    EXPECT_LT(percentile(black, 0.50), 40.0) << cam.name;
    EXPECT_LT(percentile(white, 0.999), 255.0 + 1) << cam.name;
  }
}

TEST_F(Capture, TheTextureFrameIsColour) {
  for (const auto& cam : set_->cameras) {
    ASSERT_EQ(cam.texture.type(), CV_8UC3) << cam.name;
    const cv::Scalar mean = cv::mean(cam.texture);
    EXPECT_GT(mean[0] + mean[1] + mean[2], 30.0) << cam.name << ": texture frame is black";
  }
}

TEST_F(Capture, TheTruthMeshSitsInFrontOfTheRigInEveryView) {
  const Mesh truth = io::readMesh(g_dir / "truth" / "mesh.ply");
  ASSERT_GT(truth.vertexCount(), 100);
  // The nose tip (the vertex nearest to the cameras) is on the seat axis at the seat distance.
  Eigen::Index tip = 0;
  truth.V.col(2).minCoeff(&tip);
  const Eigen::Vector3d nose = truth.V.row(tip);
  EXPECT_GT(nose.z(), 300.0);
  EXPECT_LT(nose.z(), 800.0);
  for (const auto& dev : set_->rig.cameras) {
    const Eigen::Vector2d px = calib::project(dev, nose);
    EXPECT_GT(px.x(), 0.0) << dev.name;
    EXPECT_LT(px.x(), dev.width) << dev.name;
    EXPECT_GT(px.y(), 0.0) << dev.name;
    EXPECT_LT(px.y(), dev.height) << dev.name;
  }
  // A head is tens of centimetres across, not metres or millimetres: the units were recognised.
  const Aabb box = bounds(truth);
  EXPECT_GT(box.extent().maxCoeff(), 120.0);
  EXPECT_LT(box.extent().maxCoeff(), 700.0);
}

}  // namespace

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (argc != 2) {
    std::cerr << "usage: capture_check CAPTURE_DIR\n";
    return 2;
  }
  g_dir = argv[1];
  return RUN_ALL_TESTS();
}
