// DlibFaceDetector: HOG face detection on a downscaled grey image, 68-point shape prediction at full resolution.
#include "facebooth/landmarks/dlib_detector.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/landmarks/face_frame.hpp"

#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv/cv_image.h>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace facebooth::landmarks {

struct DlibFaceDetector::Impl {
  DlibDetectorParams params;
  dlib::shape_predictor predictor;  // const operator(): shared by all threads
  // dlib's object_detector::operator() is not const (scratch buffers): one detector per concurrent caller.
  mutable std::mutex poolMutex;
  mutable std::vector<std::unique_ptr<dlib::frontal_face_detector>> pool;

  std::unique_ptr<dlib::frontal_face_detector> take() const {
    {
      std::lock_guard<std::mutex> lock(poolMutex);
      if (!pool.empty()) {
        auto d = std::move(pool.back());
        pool.pop_back();
        return d;
      }
    }
    return std::make_unique<dlib::frontal_face_detector>(dlib::get_frontal_face_detector());
  }
  void give(std::unique_ptr<dlib::frontal_face_detector> d) const {
    std::lock_guard<std::mutex> lock(poolMutex);
    pool.push_back(std::move(d));
  }

  // The model's mean shape in box coordinates ((0,0) = the box's top-left, (1,1) its bottom-right corner pixel):
  // the predictor's starting shape, the first item of the model file after its version.
  std::array<Eigen::Vector2d, 68> meanShape{};

  // The 68 points of the face in `rect` (DlibDetectorParams: jittered boxes averaged, the box refitted to them,
  // and the mean over `boxes` jittered boxes taken in the refitted box, the jaw contour 0-16 over `jawBoxes`).
  FaceDetection2D shape(const cv::Mat& grey, const dlib::rectangle& rect, int boxes, int jawBoxes) const {
    FaceDetection2D f;
    f.box = cv::Rect2d(static_cast<double>(rect.left()), static_cast<double>(rect.top()),
                       static_cast<double>(rect.width()), static_cast<double>(rect.height()));
    cv::Mat flipped;  // the mirror image, for params.mirrored
    if (params.mirrored) cv::flip(grey, flipped, 1);
    if (!params.refitBox) {
      f.points = meanOverBoxes(grey, flipped, rect, boxes, jawBoxes);
      return f;
    }
    f.points = meanOverBoxes(grey, flipped, rect, params.refitFromBoxes, params.refitFromBoxes);
    const std::optional<dlib::rectangle> refit = fitBox(f.points);
    // No refit (not a face-shaped answer): the answer in the detector's box, over `boxes`.
    if (refit || params.refitFromBoxes != boxes || jawBoxes != boxes)
      f.points = meanOverBoxes(grey, flipped, refit ? *refit : rect, boxes, jawBoxes);
    return f;
  }

  // The box (left, top, right, bottom corner pixels) in which meanShape best fits pts: per axis the least-squares
  // line p = lo + (hi − lo)·s over the 68 points. std::nullopt if it degenerates (not a face-shaped point set).
  std::optional<dlib::rectangle> fitBox(const std::array<Eigen::Vector2d, 68>& pts) const {
    double lo[2], hi[2];
    for (int k = 0; k < 2; ++k) {
      double ms = 0, mp = 0;
      for (int i = 0; i < 68; ++i) {
        ms += meanShape[i][k] / 68;
        mp += pts[i][k] / 68;
      }
      double sss = 0, ssp = 0;
      for (int i = 0; i < 68; ++i) {
        sss += (meanShape[i][k] - ms) * (meanShape[i][k] - ms);
        ssp += (meanShape[i][k] - ms) * (pts[i][k] - mp);
      }
      if (!(sss > 0)) return std::nullopt;
      const double slope = ssp / sss;  // hi − lo
      if (!(slope > 8)) return std::nullopt;
      lo[k] = mp - slope * ms;
      hi[k] = lo[k] + slope;
    }
    return dlib::rectangle(std::lround(lo[0]), std::lround(lo[1]), std::lround(hi[0]), std::lround(hi[1]));
  }

  // The points in `rect`, averaged over n jittered copies of it (the first: rect itself), the jaw contour 0-16 over
  // the first nJaw >= n copies (the same Halton boxes: its first n are those of the inner points). With
  // params.mirrored, each of the n boxes is predicted a second time in `flipped` (grey mirrored left-right; the box
  // mirrored), and those points are mirrored back with the iBUG left/right exchange; they enter the mean of the inner
  // points 17-67. Answers 0..n-1 are the direct ones, n..2n-1 (mirrored) the mirrored ones, then the jaw's extra
  // direct ones, so the inner points are the same sums whatever nJaw.
  std::array<Eigen::Vector2d, 68> meanOverBoxes(const cv::Mat& grey, const cv::Mat& flipped,
                                                const dlib::rectangle& rect, int n, int nJaw) const {
    const dlib::cv_image<unsigned char> img(grey);
    const dlib::cv_image<unsigned char> flippedImg(params.mirrored ? flipped : grey);
    nJaw = std::max(nJaw, n);
    const int paired = params.mirrored ? 2 * n : n;  // the answers of the inner points
    const int answers = paired + (nJaw - n);
    const long lastCol = grey.cols - 1;
    std::array<Eigen::Vector2d, 68> out;
    for (auto& p : out) p.setZero();
    const double cx = 0.5 * (rect.left() + rect.right()), cy = 0.5 * (rect.top() + rect.bottom());
    const double w = static_cast<double>(rect.width()), h = static_cast<double>(rect.height());
    // The predictions are independent: spread over the cores (cv::parallel_for_ runs serially when nested in
    // another parallel loop, e.g. findLandmarks' side views), summed in a fixed order (the same image gives the same
    // points whatever the threads).
    std::vector<std::array<Eigen::Vector2d, 68>> each(static_cast<std::size_t>(answers));
    cv::parallel_for_(cv::Range(0, answers), [&](const cv::Range& range) {
      for (int answer = range.start; answer < range.end; ++answer) {
        const bool mirror = params.mirrored && answer >= n && answer < paired;
        const int k = answer < n ? answer : answer < paired ? answer - n : answer - paired + n;
        // k = 0: the box itself; then Halton points (bases 2, 3, 5) in [-1, 1]³ for the x, y shift and the scale.
        const double jx = k == 0 ? 0.0 : 2.0 * halton(k, 2) - 1.0;
        const double jy = k == 0 ? 0.0 : 2.0 * halton(k, 3) - 1.0;
        const double js = k == 0 ? 0.0 : 2.0 * halton(k, 5) - 1.0;
        const double a = params.boxJitter * w;
        const double scale = 1.0 + params.boxJitter * js;
        const double bx = cx + jx * a, by = cy + jy * a, bw = 0.5 * w * scale, bh = 0.5 * h * scale;
        const dlib::rectangle box(std::lround(bx - bw), std::lround(by - bh), std::lround(bx + bw),
                                  std::lround(by + bh));
        auto& e = each[static_cast<std::size_t>(answer)];
        for (auto& p : e) p.setZero();
        if (!mirror) {
          const dlib::full_object_detection s = predictor(img, box);
          for (unsigned long i = 0; i < 68 && i < s.num_parts(); ++i)
            e[i] = Eigen::Vector2d(static_cast<double>(s.part(i).x()), static_cast<double>(s.part(i).y()));
        } else {
          const dlib::rectangle mbox(lastCol - box.right(), box.top(), lastCol - box.left(), box.bottom());
          const dlib::full_object_detection s = predictor(flippedImg, mbox);
          for (int i = 0; i < 68 && static_cast<unsigned long>(i) < s.num_parts(); ++i) {
            const auto& q = s.part(static_cast<unsigned long>(i));
            e[mirrorIndex(i)] = Eigen::Vector2d(static_cast<double>(lastCol - q.x()), static_cast<double>(q.y()));
          }
        }
      }
    });
    // The jaw contour 0-16 from the direct answers only (DlibDetectorParams::mirrored), nJaw of them.
    for (int k = 0; k < answers; ++k)
      for (int i = 0; i < 68; ++i) {
        const bool direct = k < n || k >= paired;
        if (i <= 16 ? !direct : k >= paired) continue;
        out[i] += each[static_cast<std::size_t>(k)][i] / (i <= 16 ? nJaw : paired);
      }
    return out;
  }

  // The radical inverse of k in base b (Halton sequence), in [0, 1).
  static double halton(int k, int b) {
    double f = 1.0, r = 0.0;
    for (int i = k; i > 0; i /= b) {
      f /= b;
      r += f * (i % b);
    }
    return r;
  }
};

namespace {

cv::Mat toGrey(const cv::Mat& image, const char* what) {
  if (image.empty()) throw InvalidInputError(std::string(what) + ": empty image");
  if (image.depth() != CV_8U) throw InvalidInputError(std::string(what) + ": the image is not 8-bit");
  if (image.channels() == 1) return image.isContinuous() ? image : image.clone();
  if (image.channels() == 3) {
    cv::Mat grey;
    cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);
    return grey;
  }
  throw InvalidInputError(std::string(what) + ": the image has " + std::to_string(image.channels()) +
                          " channels (grey or RGB expected)");
}

}  // namespace

DlibFaceDetector::DlibFaceDetector(DlibDetectorParams params) : impl_(std::make_unique<Impl>()) {
  impl_->params = std::move(params);
  const auto& path = impl_->params.modelPath;
  if (!(impl_->params.detectWidthPx >= 64)) {
    throw InvalidInputError("DlibFaceDetector: detectWidthPx must be at least 64 px");
  }
  if (impl_->params.upsample < 0 || impl_->params.upsample > 3) {
    throw InvalidInputError("DlibFaceDetector: upsample must be 0..3");
  }
  if (impl_->params.shapeBoxes < 1 || impl_->params.shapeBoxes > 64) {
    throw InvalidInputError("DlibFaceDetector: shapeBoxes must be 1..64");
  }
  if (impl_->params.detectBoxes < 1 || impl_->params.detectBoxes > 64) {
    throw InvalidInputError("DlibFaceDetector: detectBoxes must be 1..64");
  }
  if (impl_->params.detectJawBoxes < impl_->params.detectBoxes || impl_->params.detectJawBoxes > 64) {
    throw InvalidInputError("DlibFaceDetector: detectJawBoxes must be detectBoxes..64");
  }
  if (impl_->params.refitFromBoxes < 1 || impl_->params.refitFromBoxes > 64) {
    throw InvalidInputError("DlibFaceDetector: refitFromBoxes must be 1..64");
  }
  if (!(impl_->params.boxJitter >= 0.0 && impl_->params.boxJitter <= 0.25)) {
    throw InvalidInputError("DlibFaceDetector: boxJitter must be 0..0.25 (fraction of the box width)");
  }
  if (!std::filesystem::exists(path)) {
    throw FileError(path,
                    "missing: dlib's 68-point face landmark model comes from the Debian package libdlib-data "
                    "(apt-get install libdlib-data); it is not shipped with facebooth");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileError(path, "cannot open (dlib's 68-point face landmark model, package libdlib-data)");
  try {
    dlib::deserialize(impl_->predictor, in);
  } catch (const dlib::serialization_error& e) {
    throw FileError(path, std::string("not a dlib shape predictor model (reinstall libdlib-data): ") + e.what());
  }
  if (impl_->predictor.num_parts() != 68) {
    throw FileError(path, "the shape model has " + std::to_string(impl_->predictor.num_parts()) +
                              " points, 68 expected (shape_predictor_68_face_landmarks.dat)");
  }
  {
    // The mean shape is private to dlib's shape_predictor; it is the first item its serialize() writes.
    std::ifstream again(path, std::ios::binary);
    int version = 0;
    dlib::matrix<float, 0, 1> initial;
    try {
      dlib::deserialize(version, again);
      dlib::deserialize(initial, again);
    } catch (const dlib::serialization_error& e) {
      throw FileError(path, std::string("cannot read the shape model's mean shape: ") + e.what());
    }
    if (initial.size() != 136) throw FileError(path, "the shape model's mean shape does not have 68 points");
    for (int i = 0; i < 68; ++i) impl_->meanShape[i] = Eigen::Vector2d(initial(2 * i), initial(2 * i + 1));
  }
  impl_->give(impl_->take());  // build one face detector now, not on the first scan
}

DlibFaceDetector::~DlibFaceDetector() = default;
DlibFaceDetector::DlibFaceDetector(DlibFaceDetector&&) noexcept = default;
DlibFaceDetector& DlibFaceDetector::operator=(DlibFaceDetector&&) noexcept = default;

const DlibDetectorParams& DlibFaceDetector::params() const { return impl_->params; }

std::vector<FaceDetection2D> DlibFaceDetector::detect(const cv::Mat& image8u) const {
  const cv::Mat grey = toGrey(image8u, "DlibFaceDetector::detect");
  const double scale = std::min(1.0, impl_->params.detectWidthPx / grey.cols);
  cv::Mat small = grey;
  if (scale < 1.0) cv::resize(grey, small, cv::Size(), scale, scale, cv::INTER_AREA);
  dlib::array2d<unsigned char> img;
  dlib::assign_image(img, dlib::cv_image<unsigned char>(small));
  for (int k = 0; k < impl_->params.upsample; ++k) dlib::pyramid_up(img);
  const double toFull = 1.0 / (scale * std::pow(2.0, impl_->params.upsample));

  auto det = impl_->take();
  std::vector<dlib::rect_detection> found;
  try {
    (*det)(img, found, 0.0);
  } catch (...) {
    impl_->give(std::move(det));
    throw;
  }
  impl_->give(std::move(det));

  std::vector<FaceDetection2D> faces;
  for (const auto& r : found) {
    if (r.detection_confidence < impl_->params.minScore) continue;
    const dlib::rectangle full(std::lround(r.rect.left() * toFull), std::lround(r.rect.top() * toFull),
                               std::lround((r.rect.right() + 1) * toFull) - 1,
                               std::lround((r.rect.bottom() + 1) * toFull) - 1);
    FaceDetection2D f = impl_->shape(grey, full, impl_->params.detectBoxes, impl_->params.detectJawBoxes);
    f.score = r.detection_confidence;
    faces.push_back(f);
  }
  std::stable_sort(faces.begin(), faces.end(),
                   [](const FaceDetection2D& a, const FaceDetection2D& b) { return a.box.area() > b.box.area(); });
  return faces;
}

std::optional<FaceDetection2D> DlibFaceDetector::predictInBox(const cv::Mat& image8u, const cv::Rect2d& box) const {
  const cv::Mat grey = toGrey(image8u, "DlibFaceDetector::predictInBox");
  if (!(box.width > 1 && box.height > 1) || !std::isfinite(box.x) || !std::isfinite(box.y)) return std::nullopt;
  const cv::Rect2d overlap = box & cv::Rect2d(0, 0, grey.cols, grey.rows);
  if (overlap.area() < 0.25 * box.area()) return std::nullopt;
  const dlib::rectangle rect(std::lround(box.x), std::lround(box.y), std::lround(box.x + box.width) - 1,
                             std::lround(box.y + box.height) - 1);
  FaceDetection2D f = impl_->shape(grey, rect, impl_->params.shapeBoxes, impl_->params.shapeBoxes);
  f.score = 0;
  return f;
}

}  // namespace facebooth::landmarks
