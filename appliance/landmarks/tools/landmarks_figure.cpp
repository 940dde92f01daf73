// Development tool (not built by default): the landmarks of a simulated capture's scan, timed, compared with the
// same detections lifted onto the true surface, written as landmarks.json and drawn into the centre image.
//   landmarks_figure CAPTURE_DIR SCAN_DIR OUT.png [OUT.json [--detect-side|--centre-only]]
// CAPTURE_DIR: rig.json, cameras/<name>/texture.png, truth/mesh.ply (optional); SCAN_DIR: mesh.ply.
#include "facebooth/calibration/rig.hpp"
#include "facebooth/io/mesh_io.hpp"
#include "facebooth/landmarks/dlib_detector.hpp"
#include "facebooth/landmarks/extra_points.hpp"
#include "facebooth/landmarks/find_landmarks.hpp"
#include "facebooth/landmarks/landmarks_json.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

using namespace facebooth;
using namespace facebooth::landmarks;
namespace fs = std::filesystem;

namespace {

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void draw(const LandmarkSet& set, const calib::DeviceModel& cam, const cv::Mat& rgb, const fs::path& out) {
  cv::Mat img;
  cv::cvtColor(rgb, img, cv::COLOR_RGB2BGR);
  double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
  auto px = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector2d q = calib::project(cam, p);
    return cv::Point2d(q.x(), q.y());
  };
  for (int i = 0; i < kPointCount; ++i) {
    if (!set[i].usable()) continue;
    const cv::Point2d q = px(set[i].rigMm);
    x0 = std::min(x0, q.x), y0 = std::min(y0, q.y), x1 = std::max(x1, q.x), y1 = std::max(y1, q.y);
    const cv::Scalar colour = i < kDetectedCount ? cv::Scalar(0, 255, 255) : cv::Scalar(255, 0, 255);
    cv::circle(img, q, 3, colour, cv::FILLED, cv::LINE_AA);
    cv::putText(img, std::to_string(pointInfo(i).paperId), q + cv::Point2d(4, -3), cv::FONT_HERSHEY_SIMPLEX, 0.38,
                cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::putText(img, std::to_string(pointInfo(i).paperId), q + cv::Point2d(4, -3), cv::FONT_HERSHEY_SIMPLEX, 0.38,
                colour, 1, cv::LINE_AA);
  }
  if (set.hasFrame) {
    const Eigen::Vector3d o = set.frame.toRig(Eigen::Vector3d::Zero());
    const char* names[] = {"x", "y", "z"};
    const cv::Scalar colours[] = {cv::Scalar(0, 0, 255), cv::Scalar(0, 200, 0), cv::Scalar(255, 80, 0)};
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3d e = set.frame.toRig(40.0 * Eigen::Vector3d::Unit(a));
      cv::arrowedLine(img, px(o), px(e), colours[a], 2, cv::LINE_AA, 0, 0.15);
      x0 = std::min(x0, px(e).x), y0 = std::min(y0, px(e).y), x1 = std::max(x1, px(e).x), y1 = std::max(y1, px(e).y);
      cv::putText(img, names[a], px(e) + cv::Point2d(4, 4), cv::FONT_HERSHEY_SIMPLEX, 0.6, colours[a], 2, cv::LINE_AA);
    }
  }
  const int m = 40;
  cv::Rect crop(int(x0) - m, int(y0) - m, int(x1 - x0) + 2 * m, int(y1 - y0) + 2 * m);
  crop &= cv::Rect(0, 0, img.cols, img.rows);
  cv::imwrite(out.string(), img(crop));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << "usage: landmarks_figure CAPTURE_DIR SCAN_DIR OUT.png [OUT.json]\n";
    return 2;
  }
  try {
    const fs::path cap = argv[1], scan = argv[2];
    const calib::Rig rig = calib::readRig(cap / "rig.json");
    std::vector<CameraImage> views;
    for (const auto& c : rig.cameras) {
      cv::Mat bgr = cv::imread((cap / "cameras" / c.name / "texture.png").string(), cv::IMREAD_COLOR), rgb;
      cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      views.push_back({c.name, rgb});
    }
    const Mesh mesh = io::readMesh(scan / "mesh.ply");
    const DlibFaceDetector detector;
    FindParams params;
    for (int a = 5; a < argc; ++a) {
      if (std::string(argv[a]) == "--detect-side") params.detectInSideViews = true;
      if (std::string(argv[a]) == "--centre-only") params.useSideViews = false;
    }
    auto t0 = std::chrono::steady_clock::now();
    const measure::ClosestPointQuery tree(mesh);
    const double treeMs = msSince(t0);
    LandmarkSet set;
    double findMs = 1e9;
    for (int rep = 0; rep < 3; ++rep) {  // the best of 3 (a shared machine)
      t0 = std::chrono::steady_clock::now();
      set = findLandmarks(tree, rig, views, detector, params);
      findMs = std::min(findMs, msSince(t0));
    }
    t0 = std::chrono::steady_clock::now();
    (void)detector.detect(views[1].image);
    const double detectMs = msSince(t0);
    std::printf("tree %.1f ms (%d faces), findLandmarks %.1f ms (of which centre detection %.1f ms)\n", treeMs,
                tree.faceCount(), findMs, detectMs);
    t0 = std::chrono::steady_clock::now();
    try {
      estimateExtraPoints(mesh, tree, set);  // lmextra's points 68..75, for the figure and the JSON
    } catch (const std::exception& e) {
      std::printf("extra points failed: %s\n", e.what());
    }
    std::printf("extra points %.1f ms\n", msSince(t0));
    for (const auto& w : set.warnings) std::printf("warning %s: %s\n", w.code.c_str(), w.message.c_str());
    int multi = 0;
    for (int i = 0; i < kDetectedCount; ++i) multi += set[i].views.size() > 1;
    std::printf("points seen by >1 view: %d of 68\n", multi);
    if (fs::exists(cap / "truth" / "mesh.ply")) {
      const measure::ClosestPointQuery truthTree(io::readMesh(cap / "truth" / "mesh.ply"));
      const LandmarkSet truth = findLandmarks(truthTree, rig, views, detector, params);
      double sum = 0, sumInner = 0, worst = 0;
      int n = 0, nInner = 0;
      for (int i = 0; i < kDetectedCount; ++i) {
        if (!set[i].usable() || !truth[i].usable()) continue;
        const double e = (set[i].rigMm - truth[i].rigMm).norm();
        sum += e;
        ++n;
        if (i >= 17) sumInner += e, ++nInner;
        worst = std::max(worst, e);
        if (e > 0.5 && i >= 17) {
          std::printf("  point %d: %.2f mm; scan views", i, e);
          for (const auto& v : set[i].views) std::printf(" %s", v.c_str());
          for (const auto& f : set[i].flags) std::printf(" [%s]", f.c_str());
          std::printf("; truth views");
          for (const auto& v : truth[i].views) std::printf(" %s", v.c_str());
          for (const auto& f : truth[i].flags) std::printf(" [%s]", f.c_str());
          std::printf("\n");
        }
      }
      std::printf("lifting scan vs truth: mean %.3f mm (68 points, %d used), inner 17-67 mean %.3f mm, max %.3f mm\n",
                  sum / n, n, sumInner / nInner, worst);
    }
    draw(set, rig.cameras[1], views[1].image, argv[3]);
    if (argc > 4) writeLandmarks(set, argv[4]);
  } catch (const std::exception& e) {
    std::cerr << "landmarks_figure: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
