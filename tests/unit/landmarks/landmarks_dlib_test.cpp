// The dlib adapter on real photographs (../shared/data/photos): one face with 68 plausible points, two faces side by
// side (largest first), a blank image (none), the shape placed in a given box, concurrent use, a missing model.
#include "facebooth/core/error.hpp"
#include "facebooth/landmarks/dlib_detector.hpp"
#include "facebooth/landmarks/face_frame.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <filesystem>
#include <future>

namespace facebooth::landmarks {
namespace {

namespace fs = std::filesystem;

cv::Mat readRgb(const std::string& name) {
  cv::Mat bgr = cv::imread((fs::path(FACEBOOTH_DATA_DIR) / "photos" / name).string(), cv::IMREAD_COLOR);
  if (bgr.empty()) throw std::runtime_error("cannot read photo " + name);
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

class DlibDetector : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!fs::exists(kDlibShapeModelPath)) return;  // the tests below then skip, saying why
    detector_ = new DlibFaceDetector();
  }
  static void TearDownTestSuite() { delete detector_; }
  void SetUp() override {
    if (!detector_) GTEST_SKIP() << kDlibShapeModelPath << " is not installed (Debian package libdlib-data)";
  }
  static DlibFaceDetector* detector_;
};
DlibFaceDetector* DlibDetector::detector_ = nullptr;

Eigen::Vector2d mean(const FaceDetection2D& f, int from, int to) {
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (int i = from; i <= to; ++i) m += f.points[static_cast<std::size_t>(i)];
  return m / (to - from + 1);
}

// The 68 points make an upright frontal face inside its box.
void expectPlausible(const FaceDetection2D& f) {
  const cv::Rect2d grown(f.box.x - 0.25 * f.box.width, f.box.y - 0.25 * f.box.height, 1.5 * f.box.width,
                         1.5 * f.box.height);
  for (const auto& p : f.points) EXPECT_TRUE(grown.contains(cv::Point2d(p.x(), p.y()))) << p.transpose();
  const Eigen::Vector2d eyeR = mean(f, 36, 41), eyeL = mean(f, 42, 47), nose = f.points[30], mouth = mean(f, 48, 59);
  EXPECT_LT(eyeR.x(), nose.x());  // the subject's right eye is on the image's left
  EXPECT_GT(eyeL.x(), nose.x());
  EXPECT_LT(eyeR.y(), nose.y());  // eyes above the nose tip above the mouth above the chin
  EXPECT_LT(nose.y(), mouth.y());
  EXPECT_LT(mouth.y(), f.points[8].y());
  const double eyes = (eyeL - eyeR).norm();
  EXPECT_GT(eyes, 0.25 * f.box.width);
  EXPECT_LT(eyes, 0.6 * f.box.width);
  EXPECT_LT(f.points[0].x(), f.points[16].x());
}

TEST_F(DlibDetector, OneFaceWith68PlausiblePoints) {
  const cv::Mat photo = readRgb("obama_official_portrait_2012.jpg");
  const auto faces = detector_->detect(photo);
  ASSERT_EQ(faces.size(), 1u);
  const FaceDetection2D& f = faces[0];
  EXPECT_GT(f.score, 0.0);
  EXPECT_GT(f.box.width, 180);  // SOURCE.txt: the face is ~260 px wide
  EXPECT_LT(f.box.width, 360);
  expectPlausible(f);

  // The shape in the detector's own box is the same shape.
  const auto again = detector_->predictInBox(photo, f.box);
  ASSERT_TRUE(again.has_value());
  for (int i = 0; i < 68; ++i)
    EXPECT_LE((again->points[static_cast<std::size_t>(i)] - f.points[static_cast<std::size_t>(i)]).norm(), 1.5) << i;
  EXPECT_FALSE(detector_->predictInBox(photo, cv::Rect2d(5000, 5000, 100, 100)).has_value());

  // Grey input gives the same face; concurrent calls are safe and agree.
  cv::Mat grey;
  cv::cvtColor(photo, grey, cv::COLOR_RGB2GRAY);
  auto a = std::async(std::launch::async, [&] { return detector_->detect(grey); });
  auto b = std::async(std::launch::async, [&] { return detector_->detect(photo); });
  const auto fa = a.get(), fb = b.get();
  ASSERT_EQ(fa.size(), 1u);
  ASSERT_EQ(fb.size(), 1u);
  EXPECT_EQ(fa[0].box, fb[0].box);
  EXPECT_EQ(fa[0].points[30], fb[0].points[30]);
}

TEST_F(DlibDetector, TwoFacesLargestFirst) {
  const cv::Mat big = readRgb("obama_official_portrait_2012.jpg"), small = readRgb("astronaut_eileen_collins_nasa.png");
  cv::Mat both(std::max(big.rows, small.rows), big.cols + small.cols, CV_8UC3, cv::Scalar::all(0));
  big.copyTo(both(cv::Rect(0, 0, big.cols, big.rows)));
  small.copyTo(both(cv::Rect(big.cols, 0, small.cols, small.rows)));
  DlibDetectorParams full;
  full.detectWidthPx = both.cols;  // no downscale: the astronaut's face is only ~90 px wide
  const DlibFaceDetector detector(full);
  const auto faces = detector.detect(both);
  ASSERT_EQ(faces.size(), 2u);
  EXPECT_GT(faces[0].box.area(), faces[1].box.area());
  EXPECT_LT(faces[0].box.x + faces[0].box.width, big.cols);  // the portrait first
  EXPECT_GT(faces[1].box.x, big.cols);
  expectPlausible(faces[0]);
  expectPlausible(faces[1]);
}

TEST_F(DlibDetector, BlankImageHasNoFace) {
  EXPECT_TRUE(detector_->detect(cv::Mat(1088, 1456, CV_8UC3, cv::Scalar(128, 110, 100))).empty());
  EXPECT_TRUE(detector_->detect(cv::Mat(300, 300, CV_8UC1, cv::Scalar(0))).empty());
  EXPECT_THROW(detector_->detect(cv::Mat()), InvalidInputError);
  EXPECT_THROW(detector_->detect(cv::Mat(100, 100, CV_32FC1, cv::Scalar(0))), InvalidInputError);
}

// The points depend little on exactly where the face box is (DlibDetectorParams: jittered boxes averaged, the box
// refitted to the face through the model's mean shape): boxes moved by 5 % or scaled by 5 % move the inner points
// by 0.40 px on average (measured; one prediction in the box alone, shapeBoxes 1 without the refit: 1.12 px —
// not run here, a second model costs seconds to load), and the points are sub-pixel, not whole pixels.
TEST_F(DlibDetector, PointsBarelyMoveWithTheBox) {
  const cv::Mat photo = readRgb("obama_official_portrait_2012.jpg");
  const auto faces = detector_->detect(photo);
  ASSERT_EQ(faces.size(), 1u);
  const cv::Rect2d box = faces[0].box;
  const std::vector<cv::Rect2d> moved{
      {box.x + 0.05 * box.width, box.y, box.width, box.height},
      {box.x, box.y - 0.05 * box.height, box.width, box.height},
      {box.x - 0.025 * box.width, box.y - 0.025 * box.height, 1.05 * box.width, 1.05 * box.height}};
  const auto ref = detector_->predictInBox(photo, box);
  ASSERT_TRUE(ref.has_value());
  for (const auto& b : moved) {
    const auto f = detector_->predictInBox(photo, b);
    ASSERT_TRUE(f.has_value());
    double mean = 0;
    for (int i = 17; i < 68; ++i) mean += (f->points[i] - ref->points[i]).norm() / 51;
    EXPECT_LT(mean, 0.6) << "box " << b;
  }
  bool fractional = false;
  for (const auto& p : faces[0].points) fractional = fractional || p.x() != std::round(p.x());
  EXPECT_TRUE(fractional);
  expectPlausible(faces[0]);
}

// Each box is also predicted in the mirror image and the points mirrored back through the iBUG left/right exchange
// (DlibDetectorParams::mirrored): the answer is the same face as the direct answers alone (a wrong exchange would
// pull every paired point towards the middle), and the portrait flipped gives the mirror of the portrait's points.
TEST_F(DlibDetector, MirroredAnswersAreTheSameFace) {
  const cv::Mat photo = readRgb("obama_official_portrait_2012.jpg");
  const auto faces = detector_->detect(photo);
  ASSERT_EQ(faces.size(), 1u);
  ASSERT_TRUE(detector_->params().mirrored);
  DlibDetectorParams direct;
  direct.mirrored = false;
  const auto plain = DlibFaceDetector(direct).predictInBox(photo, faces[0].box);
  const auto both = detector_->predictInBox(photo, faces[0].box);
  ASSERT_TRUE(plain.has_value());
  ASSERT_TRUE(both.has_value());
  double mean = 0;
  for (int i = 17; i < 68; ++i) {
    const double e = (both->points[i] - plain->points[i]).norm();
    EXPECT_LT(e, 3.0) << i;
    mean += e / 51;
  }
  EXPECT_LT(mean, 1.2);
  expectPlausible(*both);

  cv::Mat flipped;
  cv::flip(photo, flipped, 1);
  const cv::Rect2d box = faces[0].box;
  const auto mirror =
      detector_->predictInBox(flipped, cv::Rect2d(photo.cols - box.x - box.width, box.y, box.width, box.height));
  ASSERT_TRUE(mirror.has_value());
  mean = 0;
  for (int i = 17; i < 68; ++i) {
    const Eigen::Vector2d m = mirror->points[static_cast<std::size_t>(mirrorIndex(i))];
    mean += (Eigen::Vector2d(photo.cols - 1 - m.x(), m.y()) - both->points[i]).norm() / 51;
  }
  EXPECT_LT(mean, 0.6);
}

// The face detect() finds is averaged over detectBoxes, its jaw contour over detectJawBoxes (the side views'
// predictInBox over shapeBoxes): with more boxes the detected face's jaw contour, which the primary view alone
// carries, jitters less with the image noise. The portrait with six draws of sensor-like noise (σ 6 grey levels): the
// mean over the 17 jaw points of each point's SD, the default 49 jaw boxes against 25 (measured 0.42 against 0.58
// px). The jaw's boxes are the first of the same Halton sequence, so the default's jaw is the 49-box answer's and its
// inner points the 25-box answer's, bit for bit.
TEST_F(DlibDetector, TheDetectedFacesJawJittersLessWithMoreBoxes) {
  ASSERT_EQ(detector_->params().detectBoxes, 25);
  ASSERT_EQ(detector_->params().detectJawBoxes, 49);
  ASSERT_EQ(detector_->params().shapeBoxes, 25);
  const cv::Mat photo = readRgb("obama_official_portrait_2012.jpg");
  DlibDetectorParams all49, all25;
  all49.detectBoxes = 49;
  all25.detectJawBoxes = 25;
  const DlibFaceDetector detector49(all49), detector25(all25);
  std::vector<FaceDetection2D> with49, with25, byDefault;
  for (int seed = 1; seed <= 6; ++seed) {
    cv::Mat noise(photo.size(), CV_16SC3);
    cv::theRNG().state = static_cast<std::uint64_t>(seed);
    cv::randn(noise, cv::Scalar::all(0), cv::Scalar::all(6));
    cv::Mat noisy;
    photo.convertTo(noisy, CV_16SC3);
    noisy += noise;
    noisy.convertTo(noisy, CV_8UC3);  // saturating
    const auto a = detector49.detect(noisy), b = detector25.detect(noisy), c = detector_->detect(noisy);
    ASSERT_EQ(a.size(), 1u);
    ASSERT_EQ(b.size(), 1u);
    ASSERT_EQ(c.size(), 1u);
    with49.push_back(a[0]);
    with25.push_back(b[0]);
    byDefault.push_back(c[0]);
    for (int i = 0; i < 68; ++i) {
      const Eigen::Vector2d& same =
          i <= 16 ? a[0].points[static_cast<std::size_t>(i)] : b[0].points[static_cast<std::size_t>(i)];
      EXPECT_EQ(c[0].points[static_cast<std::size_t>(i)].x(), same.x()) << "point " << i << ", noise draw " << seed;
      EXPECT_EQ(c[0].points[static_cast<std::size_t>(i)].y(), same.y()) << "point " << i << ", noise draw " << seed;
    }
  }
  const auto jawJitter = [](const std::vector<FaceDetection2D>& fs) {
    double sum = 0;
    for (int i = 0; i <= 16; ++i) {
      Eigen::Vector2d m = Eigen::Vector2d::Zero();
      for (const auto& f : fs) m += f.points[static_cast<std::size_t>(i)] / static_cast<double>(fs.size());
      double var = 0;
      for (const auto& f : fs) var += (f.points[static_cast<std::size_t>(i)] - m).squaredNorm();
      sum += std::sqrt(var / static_cast<double>(fs.size() - 1));
    }
    return sum / 17;
  };
  const double jDefault = jawJitter(byDefault), j25 = jawJitter(with25);
  EXPECT_LT(jDefault, 0.9 * j25) << "49 jaw boxes " << jDefault << " px, 25 boxes " << j25 << " px";
  // Apart from the jitter, the same face: the two answers' jaws agree on average within a pixel.
  double apart = 0;
  for (int i = 0; i <= 16; ++i) apart += (byDefault[0].points[i] - with25[0].points[i]).norm() / 17;
  EXPECT_LT(apart, 1.0);
}

TEST(DlibModel, BadShapeParamsAreRefused) {
  DlibDetectorParams p;
  p.shapeBoxes = 0;
  EXPECT_THROW(DlibFaceDetector{p}, InvalidInputError);
  p.shapeBoxes = 9;
  p.detectBoxes = 65;
  EXPECT_THROW(DlibFaceDetector{p}, InvalidInputError);
  p.detectBoxes = 49;
  p.detectJawBoxes = 25;  // fewer than detectBoxes
  EXPECT_THROW(DlibFaceDetector{p}, InvalidInputError);
  p.detectJawBoxes = 65;
  EXPECT_THROW(DlibFaceDetector{p}, InvalidInputError);
  p.detectJawBoxes = 49;
  p.boxJitter = 0.5;
  EXPECT_THROW(DlibFaceDetector{p}, InvalidInputError);
  p.boxJitter = 0.04;
  p.refitFromBoxes = 0;
  EXPECT_THROW(DlibFaceDetector{p}, InvalidInputError);
}

TEST(DlibModel, MissingModelNamesThePackage) {
  DlibDetectorParams p;
  p.modelPath = "/nonexistent/shape_predictor_68_face_landmarks.dat";
  try {
    DlibFaceDetector d(p);
    ADD_FAILURE() << "a missing model was accepted";
  } catch (const FileError& e) {
    EXPECT_NE(std::string(e.what()).find("libdlib-data"), std::string::npos) << e.what();
    EXPECT_EQ(e.file(), p.modelPath);
  }
  // A file that is not a model.
  p.modelPath = fs::path(FACEBOOTH_DATA_DIR) / "photos" / "SOURCE.txt";
  EXPECT_THROW(DlibFaceDetector{p}, FileError);
}

}  // namespace
}  // namespace facebooth::landmarks
