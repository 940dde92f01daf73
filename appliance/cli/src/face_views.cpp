// Picture cameras in the face frame (face_views.hpp).
#include "face_views.hpp"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <numbers>

namespace facebooth::cli {

calib::DeviceModel faceCamera(const landmarks::FaceFrame& frame, const Eigen::Vector3d& targetFace, double distanceMm,
                              double yawDeg, double pitchDeg, int width, int height, double verticalFovDeg) {
  const double yaw = yawDeg * std::numbers::pi / 180, pitch = pitchDeg * std::numbers::pi / 180;
  const Eigen::Vector3d dirFace(std::sin(yaw) * std::cos(pitch), -std::sin(pitch), std::cos(yaw) * std::cos(pitch));
  const Eigen::Vector3d eyeFace = targetFace + distanceMm * dirFace;
  return render::lookAt(frame.toRig(eyeFace), frame.toRig(targetFace), frame.R.transpose() * Eigen::Vector3d::UnitY(),
                        width, height, verticalFovDeg);
}

render::Shading naturalShading(const Mesh& mesh) {
  return mesh.hasUV() && mesh.hasTexture() ? render::Shading::Texture
         : mesh.hasColors()                ? render::Shading::VertexColour
                                           : render::Shading::Clay;
}

void caption(cv::Mat& image, const std::string& text) {
  cv::putText(image, text, {16, 34}, cv::FONT_HERSHEY_SIMPLEX, 0.8, {20, 20, 20}, 2, cv::LINE_AA);
}

}  // namespace facebooth::cli
