// BoothRenderer: renders what the booth's cameras see of a scene lit by the projector's pattern
// (structured light, mono) or by the white LED (texture, RGB), with the sensor and optics model
// of SimParams. Ray casting through Embree.
#pragma once

#include "facebooth/calibration/rig.hpp"
#include "facebooth/core/mesh.hpp"
#include "facebooth/simulator/sim_params.hpp"

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <memory>

namespace facebooth::sim {

// Per-pixel ground truth of one camera (from the ray through each pixel centre, frame 0 pose).
struct GroundTruth {
  cv::Mat pointRig;        // CV_32FC3, hit point in the rig frame (mm); NaN where nothing is hit
  cv::Mat depth;           // CV_32FC1, z of the hit in the CAMERA frame (mm); NaN where no hit
  cv::Mat projectorPixel;  // CV_32FC2, projector pixel (u, v) lighting the hit (with its lens
                           // distortion); NaN where the projector does not reach (shadow, outside)
  cv::Mat onMesh;          // CV_8UC1, 255 where the hit is the scene mesh (not the backdrop)
};

class BoothRenderer {
 public:
  // sceneInRigFrame: the scene mesh in the rig frame (mm), e.g. placeAtSeat's result. It may carry
  // a texture (+UVs), per-vertex colours, or neither (SimParams::defaultAlbedo). The backdrop of
  // SimParams is added. Per-camera geometry (hits, projector coordinates, visibility, shading) is
  // computed once, on the first render of that camera (or by prepare()).
  // \throw InvalidInputError on an invalid rig, mesh or params.
  BoothRenderer(const calib::Rig& rig, Mesh sceneInRigFrame, SimParams params = {});
  ~BoothRenderer();
  BoothRenderer(BoothRenderer&&) noexcept;
  BoothRenderer& operator=(BoothRenderer&&) noexcept;

  // The structured-light frame of camera (0 left, 1 centre, 2 right) while the projector shows
  // projectorImage (CV_8UC1, values 0..255 = pattern v·255; or CV_32FC1 with v ∈ [0,1]; size =
  // the projector's). frameIndex ≥ 0 selects the noise (and head pose when motion is on).
  // Returns CV_8UC1 (bitDepth 8) or CV_16UC1 holding 0..1023 (bitDepth 10), camera resolution.
  // const and thread-safe: cameras may be rendered in parallel from several threads.
  // \throw InvalidInputError on a bad camera index, image size/type or negative frameIndex.
  cv::Mat renderPattern(int camera, const cv::Mat& projectorImage, int frameIndex) const;

  // The colour frame of camera under the white LED + ambient (projector dark, i.e. its black
  // level only): CV_8UC3 RGB (R first), sRGB-encoded like a colour camera's ISP output.
  cv::Mat renderTexture(int camera, int frameIndex) const;

  // What camera really sees (for tests and accuracy evaluation of later stages).
  GroundTruth groundTruth(int camera) const;

  // The exposures camera uses (e⁻ for albedo 1 under projector white / under the LED at the seat):
  // metered on the scene when SimParams::autoExposure is on, else the configured values.
  double patternExposureElectrons(int camera) const;
  double textureExposureElectrons(int camera) const;

  // Precomputes the geometry of camera now (otherwise done by the first render). Thread-safe.
  void prepare(int camera) const;

  // The rigid head motion of frame frameIndex (x_frame = T·x_scene, rig frame); identity when
  // SimParams::headMotion is off.
  Eigen::Isometry3d headPose(int frameIndex) const;

  const calib::Rig& rig() const;
  const SimParams& params() const;
  int cameraCount() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace facebooth::sim
