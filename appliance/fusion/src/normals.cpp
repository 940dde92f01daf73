// Normals of an organised point cloud from a plane fit over its camera-grid neighbours.
#include "facebooth/core/error.hpp"
#include "facebooth/fusion/registration.hpp"

#include <Eigen/Eigenvalues>
#include <opencv2/core.hpp>

#include <cmath>
#include <string>

namespace facebooth::fusion {

void estimateNormals(sl::PointCloud& cloud, const NormalParams& params) {
  const std::size_t n = cloud.size();
  if (cloud.normals.size() != n || cloud.pixel.size() != n)
    throw InvalidInputError("estimateNormals: the cloud has " + std::to_string(n) + " points, " +
                            std::to_string(cloud.normals.size()) + " normals and " +
                            std::to_string(cloud.pixel.size()) + " pixels");
  if (params.radiusPx < 1 || !(params.maxNeighbourDistanceMm > 0))
    throw InvalidInputError("estimateNormals: radiusPx and maxNeighbourDistanceMm must be positive");
  if (n == 0) return;
  int w = 0, h = 0;
  for (const auto& px : cloud.pixel) {
    if (!(px.x() >= 0 && px.y() >= 0 && px.x() < 1e5f && px.y() < 1e5f))
      throw InvalidInputError("estimateNormals: a point has no valid camera pixel");
    w = std::max(w, int(std::lround(px.x())) + 1);
    h = std::max(h, int(std::lround(px.y())) + 1);
  }
  cv::Mat index(h, w, CV_32SC1, cv::Scalar(-1));
  for (std::size_t i = 0; i < n; ++i)
    index.at<int>(int(std::lround(cloud.pixel[i].y())), int(std::lround(cloud.pixel[i].x()))) = int(i);
  std::vector<Eigen::Vector3f> out(cloud.normals);
  const float maxD2 = float(params.maxNeighbourDistanceMm * params.maxNeighbourDistanceMm);
  const int r = params.radiusPx;
  cv::parallel_for_(cv::Range(0, int(n)), [&](const cv::Range& range) {
    for (int i = range.start; i < range.end; ++i) {
      const Eigen::Vector3f p = cloud.points[std::size_t(i)];
      const int u = int(std::lround(cloud.pixel[std::size_t(i)].x())),
                v = int(std::lround(cloud.pixel[std::size_t(i)].y()));
      Eigen::Vector3d s = Eigen::Vector3d::Zero();
      Eigen::Matrix3d ss = Eigen::Matrix3d::Zero();
      int count = 0;
      for (int y = std::max(0, v - r); y <= std::min(h - 1, v + r); ++y) {
        const int* row = index.ptr<int>(y);
        for (int x = std::max(0, u - r); x <= std::min(w - 1, u + r); ++x) {
          const int j = row[x];
          if (j < 0) continue;
          const Eigen::Vector3f d = cloud.points[std::size_t(j)] - p;
          if (d.squaredNorm() > maxD2) continue;
          const Eigen::Vector3d dd = d.cast<double>();
          s += dd;
          ss += dd * dd.transpose();
          ++count;
        }
      }
      if (count < 3) continue;
      const Eigen::Matrix3d cov = ss / count - (s / count) * (s / count).transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
      eig.computeDirect(cov);
      Eigen::Vector3f nn = eig.eigenvectors().col(0).cast<float>();
      if (!nn.allFinite() || nn.squaredNorm() < 0.5f) continue;
      if (nn.dot(cloud.normals[std::size_t(i)]) < 0) nn = -nn;
      out[std::size_t(i)] = nn.normalized();
    }
  });
  cloud.normals = std::move(out);
}

}  // namespace facebooth::fusion
