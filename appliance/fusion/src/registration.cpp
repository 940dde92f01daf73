// Point-to-plane ICP (Low 2004 linearisation) with a nanoflann k-d tree on the target.
#include "facebooth/fusion/registration.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"

#include <Eigen/Cholesky>
#include <nanoflann.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace facebooth::fusion {
namespace {

struct TargetPoints {
  std::vector<Eigen::Vector3f> p, n;
  std::size_t kdtree_get_point_count() const { return p.size(); }
  float kdtree_get_pt(std::size_t i, std::size_t d) const { return p[i][Eigen::Index(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, TargetPoints>, TargetPoints, 3>;

void checkCloud(const sl::PointCloud& c, const char* what) {
  if (c.points.empty()) throw InvalidInputError(std::string("alignPointToPlane: the ") + what + " cloud is empty");
  if (c.normals.size() != c.points.size())
    throw InvalidInputError(std::string("alignPointToPlane: the ") + what + " cloud has " +
                            std::to_string(c.normals.size()) + " normals for " + std::to_string(c.points.size()) +
                            " points");
}

struct Pair {
  Eigen::Vector3d p;  // source sample under the current transform
  Eigen::Vector3d n;  // target normal
  double r = 0;       // signed point-to-plane residual (mm)
  bool ok = false;
};

}  // namespace

void transformCloud(sl::PointCloud& cloud, const Eigen::Isometry3d& t) {
  const Eigen::Matrix3f R = t.linear().cast<float>();
  const Eigen::Vector3f tr = t.translation().cast<float>();
  for (auto& p : cloud.points) p = R * p + tr;
  for (auto& n : cloud.normals) n = R * n;
}

IcpResult alignPointToPlane(const sl::PointCloud& source, const sl::PointCloud& target, const IcpParams& params) {
  checkCloud(source, "source");
  checkCloud(target, "target");
  if (params.maxIterations < 1 || !(params.maxCorrespondenceMm > 0) || params.maxSamples < 1 ||
      !(params.maxNormalAngleDeg > 0) || !(params.huberMm > 0) || params.maxTargetPoints < 1)
    throw InvalidInputError(
        "alignPointToPlane: maxIterations, maxCorrespondenceMm, maxNormalAngleDeg, maxSamples, "
        "huberMm and maxTargetPoints must be positive");
  TargetPoints tgt;
  const std::size_t tStride =
      std::max<std::size_t>(1, (target.size() + params.maxTargetPoints - 1) / params.maxTargetPoints);
  for (std::size_t i = 0; i < target.size(); i += tStride) {
    if (!target.points[i].allFinite() || !target.normals[i].allFinite()) continue;
    tgt.p.push_back(target.points[i]);
    tgt.n.push_back(target.normals[i]);
  }
  if (tgt.p.empty()) throw InvalidInputError("alignPointToPlane: the target cloud has no finite point");
  const Tree tree(3, tgt, nanoflann::KDTreeSingleIndexAdaptorParams(16));

  std::vector<Eigen::Vector3d> samples, sampleNormals;
  const std::size_t sStride = std::max<std::size_t>(1, (source.size() + params.maxSamples - 1) / params.maxSamples);
  for (std::size_t i = 0; i < source.size(); i += sStride) {
    if (!source.points[i].allFinite() || !source.normals[i].allFinite()) continue;
    samples.push_back(source.points[i].cast<double>());
    sampleNormals.push_back(source.normals[i].cast<double>());
  }
  if (samples.empty()) throw InvalidInputError("alignPointToPlane: the source cloud has no finite point");
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& s : samples) centroid += s;
  centroid /= double(samples.size());
  double radius = 0;
  for (const auto& s : samples) radius = std::max(radius, (s - centroid).norm());

  const double maxDist2 = params.maxCorrespondenceMm * params.maxCorrespondenceMm;
  const double minCos = std::cos(params.maxNormalAngleDeg * std::numbers::pi / 180.0);
  std::vector<Pair> pairs(samples.size());
  auto match = [&](const Eigen::Isometry3d& T) {
    cv::parallel_for_(cv::Range(0, int(samples.size())), [&](const cv::Range& range) {
      for (int i = range.start; i < range.end; ++i) {
        Pair& pr = pairs[std::size_t(i)];
        pr.ok = false;
        pr.p = T * samples[std::size_t(i)];
        const Eigen::Vector3f q = pr.p.cast<float>();
        std::uint32_t idx = 0;
        float d2 = 0;
        if (tree.knnSearch(q.data(), 1, &idx, &d2) != 1 || double(d2) > maxDist2) continue;
        const Eigen::Vector3d n = tgt.n[idx].cast<double>();
        if (n.dot(T.linear() * sampleNormals[std::size_t(i)]) < minCos) continue;
        pr.n = n;
        pr.r = n.dot(pr.p - tgt.p[idx].cast<double>());
        pr.ok = true;
      }
    });
    std::size_t count = 0;
    double sq = 0;
    for (const auto& pr : pairs)
      if (pr.ok) {
        ++count;
        sq += pr.r * pr.r;
      }
    return std::pair{count, count ? std::sqrt(sq / double(count)) : 0.0};
  };

  IcpResult result;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int it = 0; it < params.maxIterations; ++it) {
    const auto [count, rms] = match(T);
    if (it == 0) result.rmsBeforeMm = rms;
    if (count < params.minPairs) {
      logger("recon")->warn("ICP: only {} pairs within {} mm (iteration {}): no overlap, no correction", count,
                            params.maxCorrespondenceMm, it);
      IcpResult none;
      none.pairs = count;
      none.rmsBeforeMm = none.rmsAfterMm = result.rmsBeforeMm;
      none.iterations = it;
      return none;
    }
    // Linearised step about the samples' centroid (well conditioned): r + [(p - c) × n]·ω + n·τ -> min.
    const Eigen::Vector3d c = T * centroid;
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    for (const auto& pr : pairs) {
      if (!pr.ok) continue;
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = (pr.p - c).cross(pr.n);
      J.tail<3>() = pr.n;
      const double w = std::abs(pr.r) <= params.huberMm ? 1.0 : params.huberMm / std::abs(pr.r);
      A.selfadjointView<Eigen::Lower>().rankUpdate(J, w);
      b -= w * pr.r * J;
    }
    A = A.selfadjointView<Eigen::Lower>();
    // A tiny ridge keeps directions the surface does not constrain (sliding along a plane) at zero motion.
    A.diagonal().array() += 1e-9 * A.trace();
    const Eigen::Matrix<double, 6, 1> x = A.ldlt().solve(b);
    const Eigen::Vector3d omega = x.head<3>(), tau = x.tail<3>();
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    if (omega.norm() > 0) step.linear() = Eigen::AngleAxisd(omega.norm(), omega.normalized()).toRotationMatrix();
    step.translation() = c - step.linear() * c + tau;
    T = step * T;
    result.iterations = it + 1;
    if (tau.norm() + omega.norm() * radius < params.convergenceMm) {
      result.converged = true;
      break;
    }
  }
  const auto [count, rms] = match(T);
  result.pairs = count;
  result.rmsAfterMm = rms;
  if (count < params.minPairs) {
    result.converged = false;
    result.transform = Eigen::Isometry3d::Identity();
    return result;
  }
  result.transform = T;
  result.translationMm = T.translation().norm();
  result.rotationDeg = Eigen::AngleAxisd(T.linear()).angle() * 180.0 / std::numbers::pi;
  return result;
}

}  // namespace facebooth::fusion
