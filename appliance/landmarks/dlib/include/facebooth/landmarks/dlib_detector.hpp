// FaceDetector2D through dlib: the HOG frontal face detector on a downscaled image and the 68-point shape
// predictor (iBUG 300-W model) at full resolution. The model file comes from Debian's libdlib-data and is never
// copied into this repository (its training data forbids commercial redistribution).
#pragma once

#include "facebooth/landmarks/detector.hpp"

#include <filesystem>
#include <memory>

namespace facebooth::landmarks {

inline constexpr const char* kDlibShapeModelPath = "/usr/share/dlib/shape_predictor_68_face_landmarks.dat";

struct DlibDetectorParams {
  std::filesystem::path modelPath = kDlibShapeModelPath;  // dlib's 68-point shape_predictor file
  double detectWidthPx = 480.0;  // px: the face detector runs on the image downscaled to this width (never
                                 // upscaled); dlib finds faces ≥ ~80 px wide there, i.e. ≥ 80·W/480 px in the image
  int upsample = 0;       // dlib pyramid up-samplings of the downscaled image (0 = none; each one doubles the
                          // work and halves the smallest face found)
  double minScore = 0.0;  // detections with a lower dlib score are ignored
  // The 68 points are the mean of the shape predictor's answers in the face box and in shapeBoxes − 1 copies of
  // it shifted and scaled by up to ±boxJitter of its width (a fixed Halton pattern: the same image gives the same
  // points). One answer alone is whole pixels and jumps with the box (the detector's boxes move in steps from one
  // noisy frame to the next) and with the image noise (the trees compare single pixels); the mean is sub-pixel and
  // much less sensitive to either. Each answer costs ~1-3 ms. shapeBoxes 1 = the box alone (1..64). Fran, 7 noise
  // seeds, SD per point of the inner points 17-67, mean / worst: 9 boxes 0.33 / 0.88 mm, 25 boxes 0.18 / 0.34 mm,
  // 49 boxes 0.15 / 0.36 mm (landmark_eval; wider jitter, 0.06-0.08, was worse, 0.03 no better).
  int shapeBoxes = 25;
  // The face that detect() finds (findLandmarks' primary view, the centre camera) is averaged over detectBoxes
  // (1..64); predictInBox (the side views) over shapeBoxes. The primary view alone carries the jaw contour 0-16 (a
  // silhouette: another camera sees another curve) and the mouth corners. Measured in session 21 over noise seeds
  // 7-11 of five scans (landmarks README): 49 boxes took the jaw's mean SD from 0.25-0.54 to 0.21-0.49 mm, the worst
  // inner point from 0.25-0.45 to 0.18-0.38 mm and MediaPipe's bigonial width from 0.204 to 0.118 mm, for ~30 ms
  // per scan. The inner points stay at 25: in session 22, over every slider on the 25 seed scans, 49 boxes for all
  // the points put five seams over 5 degrees against three with 25 (the ICT scan's seed-10 lower lip, fullness 3.0
  // -> 6.4 and projection 3.0 -> 5.1, at the open mouth's rim: landmarks README, session 22); the jaw takes 49.
  int detectBoxes = 25;
  // ... and its jaw contour 0-16 over detectJawBoxes (detectBoxes..64) of the same Halton boxes (the first
  // detectBoxes are the inner points' boxes, so those stay the same). The jaw is where more boxes help most and the
  // inner points are where they moved the editor's lip seams (session 22, landmarks README): over seeds 7-11 of five
  // scans 49 jaw boxes take the jaw's mean SD 0.25-0.54 -> 0.21-0.47 mm and MediaPipe's bigonial width 0.204 -> 0.118
  // mm with every inner point as at 25, for 24 more predictions (landmark stage 192 -> 199 ms).
  int detectJawBoxes = 49;
  double boxJitter = 0.04;  // fraction of the box width (0..0.25)
  // After that first answer, the box is refitted to it — the box in which the model's mean shape (its starting
  // shape, in box coordinates) best fits those points, least squares per axis — and the points are predicted again
  // (jittered) in that box. So the final box follows the face itself, not the detector's box, which moves in HOG
  // cell steps (24 px at full resolution) with the image noise, nor a box carried over from another view.
  bool refitBox = true;
  // Boxes of the first answer, the one the box is refitted to (with refitBox; 1..64). It only places the box, so
  // fewer boxes serve; the final answer in the refitted box is the mean over shapeBoxes.
  int refitFromBoxes = 9;
  // Each box's answer is also taken in the mirror image (the box mirrored, the points mirrored back with the iBUG
  // left/right exchange), and both enter the mean of the inner points 17-67: twice the predictions. fran_cut, 3 noise
  // seeds, SD of the inner points mean / worst: 0.19 / 0.45 mm without, 0.12 / 0.27 mm with (landmarks README). The
  // jaw contour 0-16 keeps the direct answers alone: it is a silhouette, which the mirrored trees place ~0.3 mm
  // outward (bigonial width +0.6 mm), and their mean made the width's SD over the seeds larger on all three scans.
  bool mirrored = true;
};

class DlibFaceDetector final : public FaceDetector2D {
 public:
  // Loads the shape model. \throw FileError naming the file and the package ("install libdlib-data") when it is
  // missing or unreadable.
  explicit DlibFaceDetector(DlibDetectorParams params = {});
  ~DlibFaceDetector() override;
  DlibFaceDetector(DlibFaceDetector&&) noexcept;
  DlibFaceDetector& operator=(DlibFaceDetector&&) noexcept;

  std::vector<FaceDetection2D> detect(const cv::Mat& image8u) const override;
  std::optional<FaceDetection2D> predictInBox(const cv::Mat& image8u, const cv::Rect2d& box) const override;

  const DlibDetectorParams& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facebooth::landmarks
