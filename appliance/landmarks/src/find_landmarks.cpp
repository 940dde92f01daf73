// findLandmarks: detection in the primary view, shape prediction in the others at the projected box, lifting, frame.
#include "facebooth/landmarks/find_landmarks.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"

#include <opencv2/core/utility.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace facebooth::landmarks {
namespace {

int cameraIndex(const calib::Rig& rig, const std::string& name) {
  for (std::size_t i = 0; i < rig.cameras.size(); ++i) {
    if (rig.cameras[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

// Eye aspect ratio (Soukupová & Čech 2016): mean lid gap over eye width, both eyes.
double eyeAspectRatio(const FaceDetection2D& f) {
  auto p = [&](int i) { return f.points[static_cast<std::size_t>(i)]; };
  auto ear = [&](int c0, int u1, int u2, int c3, int l4, int l5) {
    const double w = (p(c0) - p(c3)).norm();
    return w > 0 ? ((p(u1) - p(l5)).norm() + (p(u2) - p(l4)).norm()) / (2.0 * w) : 0.0;
  };
  return 0.5 * (ear(36, 37, 38, 39, 40, 41) + ear(42, 43, 44, 45, 46, 47));
}

cv::Rect2d pointBox(const std::vector<Eigen::Vector2d>& pts) {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  for (const auto& p : pts) {
    x0 = std::min(x0, p.x());
    y0 = std::min(y0, p.y());
    x1 = std::max(x1, p.x());
    y1 = std::max(y1, p.y());
  }
  return {x0, y0, x1 - x0, y1 - y0};
}

std::string fmt0(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f", v);
  return buf;
}

}  // namespace

LandmarkSet findLandmarks(const measure::ClosestPointQuery& tree, const calib::Rig& rig,
                          const std::vector<CameraImage>& views, const FaceDetector2D& detector,
                          const FindParams& params) {
  auto log = logger("landmarks");
  if (views.empty()) throw InvalidInputError("findLandmarks: no camera image given");
  std::vector<int> cam(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) {
    const CameraImage& view = views[v];
    cam[v] = cameraIndex(rig, view.camera);
    if (cam[v] < 0) throw InvalidInputError("findLandmarks: no camera named '" + view.camera + "' in the rig");
    if (view.image.empty()) throw InvalidInputError("findLandmarks: the " + view.camera + " image is empty");
    if (view.image.depth() != CV_8U || (view.image.channels() != 1 && view.image.channels() != 3)) {
      throw InvalidInputError("findLandmarks: the " + view.camera + " image is not 8-bit grey or RGB");
    }
    const calib::DeviceModel& d = rig.cameras[static_cast<std::size_t>(cam[v])];
    if (view.image.cols != d.width || view.image.rows != d.height) {
      throw InvalidInputError("findLandmarks: the " + view.camera + " image is " + std::to_string(view.image.cols) +
                              "x" + std::to_string(view.image.rows) + ", the rig's camera " + std::to_string(d.width) +
                              "x" + std::to_string(d.height));
    }
  }

  // 1. detection: the centre camera first (the subject faces it), then the others.
  std::vector<std::size_t> order(views.size());
  for (std::size_t v = 0; v < views.size(); ++v) order[v] = v;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return (views[a].camera == "centre") > (views[b].camera == "centre");
  });
  LandmarkSet result;
  std::size_t primary = views.size();
  FaceDetection2D face;
  std::string tried;
  for (std::size_t v : order) {
    std::vector<FaceDetection2D> faces = detector.detect(views[v].image);
    tried += (tried.empty() ? "" : ", ") + views[v].camera;
    if (faces.empty()) {
      log->info("no face found in the {} image", views[v].camera);
      continue;
    }
    std::stable_sort(faces.begin(), faces.end(),
                     [](const FaceDetection2D& a, const FaceDetection2D& b) { return a.box.area() > b.box.area(); });
    if (faces.size() > 1) {
      result.warnings.push_back({"two-faces", std::to_string(faces.size()) + " faces in the " + views[v].camera +
                                                  " image: the largest (" + fmt0(faces[0].box.width) +
                                                  " px wide) is used, the next is " + fmt0(faces[1].box.width) +
                                                  " px wide"});
    }
    if (faces[0].box.width < params.minFaceWidthPx) {
      throw InvalidInputError("face too small: " + fmt0(faces[0].box.width) + " px wide in the " + views[v].camera +
                              " image (minimum " + fmt0(params.minFaceWidthPx) + " px); move the subject closer");
    }
    primary = v;
    face = faces[0];
    break;
  }
  if (primary == views.size()) throw InvalidInputError("no face found in any camera image (" + tried + ")");

  std::vector<ViewDetection> detections{{views[primary].camera, face, true}};

  // 2. the other views: the primary points lifted and projected, the box placed around them like the detector's.
  if (params.useSideViews && views.size() > 1) {
    LiftParams quick = params.lift;
    quick.holeFallback = false;  // only the inner points' positions are needed for the boxes
    const LandmarkSet first = liftDetections(tree, rig, detections, quick);
    std::vector<std::size_t> others;
    for (std::size_t v = 0; v < views.size(); ++v) {
      if (v != primary) others.push_back(v);
    }
    std::vector<std::optional<FaceDetection2D>> found(others.size());
    cv::parallel_for_(cv::Range(0, static_cast<int>(others.size())), [&](const cv::Range& range) {
      for (int k = range.start; k < range.end; ++k) {
        const std::size_t v = others[static_cast<std::size_t>(k)];
        const calib::DeviceModel& d = rig.cameras[static_cast<std::size_t>(cam[v])];
        std::vector<Eigen::Vector2d> src, dst;
        // Inner points only: a jaw-contour ray passes the cheek's silhouette and may hit the ear or neck far
        // behind, which would stretch the projected box.
        for (int i = 17; i < kDetectedCount; ++i) {
          if (!first[i].usable()) continue;
          if (calib::toDevice(d, first[i].rigMm).z() <= 0) continue;
          src.push_back(face.points[static_cast<std::size_t>(i)]);
          dst.push_back(calib::project(d, first[i].rigMm));
        }
        if (dst.size() < 20) {
          log->debug("{} view: only {} landmarks project into it, no shape predicted", views[v].camera, dst.size());
          continue;
        }
        const cv::Rect2d a = pointBox(src), b = pointBox(dst);
        if (a.width <= 0 || a.height <= 0) continue;
        // Same relation of box to points as in the primary view; the box's scale follows the projected height
        // (foreshortening narrows a turned face but not its height).
        const double sy = b.height / a.height;
        const double sx = sy;
        const cv::Rect2d box(
            b.x + b.width / 2 + (face.box.x + face.box.width / 2 - (a.x + a.width / 2)) * sx - face.box.width * sx / 2,
            b.y + (face.box.y - a.y) * sy, face.box.width * sx, face.box.height * sy);
        const cv::Rect2d image(0, 0, d.width, d.height);
        log->debug(
            "{} view: inner points {:.0f},{:.0f} {:.0f}x{:.0f} in the primary view, {:.0f},{:.0f} {:.0f}x{:.0f} "
            "projected; face box {:.0f},{:.0f} {:.0f}x{:.0f}",
            views[v].camera, a.x, a.y, a.width, a.height, b.x, b.y, b.width, b.height, box.x, box.y, box.width,
            box.height);
        if ((box & image).area() < 0.5 * box.area()) {
          log->debug("{} view: the projected face box ({:.0f},{:.0f} {:.0f}x{:.0f}) lies mostly outside the image",
                     views[v].camera, box.x, box.y, box.width, box.height);
          continue;
        }
        if (params.detectInSideViews) {
          // The detector's own box in that view, if one matches the projected face: the shape model was trained on
          // its boxes, and in a side view they differ from a box carried over from the primary view.
          double bestIou = params.sideViewMinIou;
          for (const FaceDetection2D& f : detector.detect(views[v].image)) {
            const double iou = (f.box & box).area() / (f.box | box).area();
            if (iou >= bestIou) {
              bestIou = iou;
              found[static_cast<std::size_t>(k)] = f;
            }
          }
          if (found[static_cast<std::size_t>(k)]) continue;
          log->debug("{} view: no detected face matches the projected box; the shape is placed in that box",
                     views[v].camera);
        }
        found[static_cast<std::size_t>(k)] = detector.predictInBox(views[v].image, box);
      }
    });
    for (std::size_t k = 0; k < others.size(); ++k) {
      if (found[k]) detections.push_back({views[others[k]].camera, *found[k], false});
    }
  }

  // 3. lifting and the frame.
  LandmarkSet set = liftDetections(tree, rig, detections, params.lift);
  set.warnings.insert(set.warnings.begin(), result.warnings.begin(), result.warnings.end());
  const double ear = eyeAspectRatio(face);
  if (ear < params.eyesClosedRatio) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "the eyes look closed (eye aspect ratio %.2f < %.2f): the eyelid points are the closed lids", ear,
                  params.eyesClosedRatio);
    set.warnings.push_back({"eyes-closed", buf});
    for (int i : {37, 38, 40, 41, 43, 44, 46, 47}) {
      if (set[i].usable()) set[i].flags.push_back("eyes-closed");
    }
  }
  try {
    refitFaceFrame(set, params.frame);
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(std::string("the face frame cannot be fitted (too few landmarks on the mesh): ") +
                            e.what());
  }
  log->debug("landmarks: {} views, {} warnings", detections.size(), set.warnings.size());
  return set;
}

LandmarkSet findLandmarks(const Mesh& meshRig, const calib::Rig& rig, const std::vector<CameraImage>& views,
                          const FaceDetector2D& detector, const FindParams& params) {
  const measure::ClosestPointQuery tree(meshRig);
  return findLandmarks(tree, rig, views, detector, params);
}

}  // namespace facebooth::landmarks
