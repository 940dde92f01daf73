// The landmark picture (render + overlay on the scan, views placed in the face frame).
#include "landmark_picture.hpp"

#include "face_views.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/landmarks/points.hpp"
#include "facebooth/render/overlay.hpp"

#include <opencv2/imgproc.hpp>

#include <string>

namespace facebooth::cli {
namespace {

cv::Mat panel(const Mesh& mesh, const landmarks::LandmarkSet& set, int height, double yawDeg, double pitchDeg,
              const std::string& title) {
  const int width = height * 9 / 11;
  const landmarks::FaceFrame& f = set.frame;
  // The view looks at a point 30 mm below the nasion (mid-face, with the hairline and the submental point in the
  // picture) from 520 mm.
  const calib::DeviceModel cam = faceCamera(f, Eigen::Vector3d(0, -30, 0), 520.0, yawDeg, pitchDeg, width, height, 26.0);
  render::Rendering r = render::renderMesh(mesh, cam, {.shading = naturalShading(mesh), .ambient = 0.55, .diffuse = 0.5});

  std::vector<render::Marker> markers;
  for (int i = 0; i < landmarks::kPointCount; ++i) {
    const landmarks::Landmark& p = set[i];
    if (!p.usable()) continue;
    Eigen::Vector3d colour = p.source == landmarks::Source::Manual      ? Eigen::Vector3d(0.1, 0.75, 0.2)
                             : p.source == landmarks::Source::Estimated ? Eigen::Vector3d(0.15, 0.35, 1.0)
                                                                        : Eigen::Vector3d(0.95, 0.1, 0.1);
    if (p.confidence < 0.5) colour = 0.45 * colour + Eigen::Vector3d::Constant(0.45);
    markers.push_back({p.rigMm, std::to_string(landmarks::pointInfo(i).paperId), colour});
  }
  render::drawMarkers(r, cam, markers, 3, 0.36);
  render::drawAxes(r, cam, f.toRig(Eigen::Vector3d::Zero()), f.R.transpose(), 40.0);
  caption(r.image, title);
  return r.image;
}

}  // namespace

cv::Mat landmarkPicture(const Mesh& meshRig, const landmarks::LandmarkSet& set, int panelHeight) {
  if (!set.hasFrame) throw InvalidInputError("landmark picture: the landmarks have no face frame");
  if (panelHeight < 200) throw InvalidInputError("landmark picture: the panel height must be at least 200 px");
  const cv::Mat front = panel(meshRig, set, panelHeight, 0, 0, "front");
  const cv::Mat side = panel(meshRig, set, panelHeight, -40, 12, "three-quarter, subject's right, from below");
  cv::Mat out;
  cv::hconcat(front, side, out);
  const int y = out.rows - 16;
  const auto legend = [&](int x, const cv::Scalar& c, const std::string& text) {
    cv::circle(out, {x, y - 5}, 6, c, cv::FILLED, cv::LINE_AA);
    cv::putText(out, text, {x + 12, y}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {20, 20, 20}, 1, cv::LINE_AA);
  };
  legend(16, {242, 25, 25}, "detected (dlib, lifted)");
  legend(260, {38, 90, 255}, "estimated (68-73)");
  legend(470, {25, 190, 50}, "manual");
  cv::putText(out, "pale = confidence < 0.5, hollow = hidden; axes: face frame x (red) y (green) z (blue), 40 mm",
              {600, y}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {20, 20, 20}, 1, cv::LINE_AA);
  return out;
}

}  // namespace facebooth::cli
