// Scan-to-reference distances, completeness and the frontal face region (see surface_comparison.hpp, README.md).
#include "facebooth/measure/surface_comparison.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <numeric>
#include <string>

namespace facebooth::measure {
namespace {

double deg2rad(double deg) { return deg * std::numbers::pi / 180.0; }

void checkParams(const ComparisonParams& p) {
  auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v))
      throw InvalidInputError(std::string("comparison parameters: ") + name + " must be a positive number, not " +
                              std::to_string(v));
  };
  positive(p.completenessToleranceMm, "completenessToleranceMm");
  positive(p.samplesPerMm2, "samplesPerMm2");
  positive(p.regionRadiusMm, "regionRadiusMm");
  positive(p.visibilityToleranceMm, "visibilityToleranceMm");
  positive(p.maxDepthBehindNoseTipMm, "maxDepthBehindNoseTipMm");
  if (!(p.noseConeDeg > 0 && p.noseConeDeg < 90))
    throw InvalidInputError("comparison parameters: noseConeDeg must lie in (0, 90) degrees");
  if (!(p.maxFacingAngleDeg > 0 && p.maxFacingAngleDeg <= 90))
    throw InvalidInputError("comparison parameters: maxFacingAngleDeg must lie in (0, 90] degrees");
}

void checkMesh(const Mesh& mesh, const char* which) {
  if (mesh.vertexCount() == 0 || mesh.faceCount() == 0)
    throw InvalidInputError(std::string(which) + " mesh: it has no triangles");
  try {
    validate(mesh);
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(std::string(which) + " mesh: " + e.what());
  }
}

Eigen::Vector3d centroid(const Mesh& m, int f) {
  return (m.V.row(m.F(f, 0)) + m.V.row(m.F(f, 1)) + m.V.row(m.F(f, 2))).transpose() / 3.0;
}

// Sample (u, v) of the k×k subdivision of a triangle (weights of corners b and c): the k(k+1)/2 upright and
// k(k-1)/2 inverted congruent sub-triangles, each sampled at its centroid.
template <class Fn>
void forEachSubTriangleCentroid(int k, Fn&& fn) {
  const double inv = 1.0 / k;
  for (int i = 0; i < k; ++i)
    for (int j = 0; i + j < k; ++j) {
      fn((i + 1.0 / 3) * inv, (j + 1.0 / 3) * inv);
      if (i + j < k - 1) fn((i + 2.0 / 3) * inv, (j + 2.0 / 3) * inv);
    }
}

}  // namespace

CompareRegion parseCompareRegion(std::string_view name) {
  if (name == "face") return CompareRegion::Face;
  if (name == "all") return CompareRegion::All;
  throw InvalidInputError("unknown comparison region '" + std::string(name) + "' (use face or all)");
}

Eigen::Vector3d noseTip(const Mesh& reference, double noseConeDeg) {
  const double cosCone = std::cos(deg2rad(noseConeDeg));
  double best = std::numeric_limits<double>::infinity();
  Eigen::Index bestRow = -1;
  for (Eigen::Index i = 0; i < reference.V.rows(); ++i) {
    const Eigen::Vector3d p = reference.V.row(i).transpose();
    const double r = p.norm();
    if (r > 0 && p.z() >= cosCone * r && r < best) {
      best = r;
      bestRow = i;
    }
  }
  if (bestRow < 0)
    throw InvalidInputError("reference mesh: no surface within " + std::to_string(noseConeDeg) +
                            " degrees of the centre camera's optical axis: no face in front of the camera to find the "
                            "nose tip of (is the mesh in the rig frame, mm?)");
  return reference.V.row(bestRow).transpose();
}

bool visibleFromCentreCamera(const ClosestPointQuery& tree, const Eigen::Vector3d& point, double toleranceMm) {
  const double r = point.norm();
  if (!(r > toleranceMm)) return false;  // at the camera itself: not a point the camera images
  const auto hit = tree.firstHit(Eigen::Vector3d::Zero(), point / r, 0.0, r - toleranceMm);
  return hit.face < 0;
}

std::vector<bool> frontalFaceRegion(const Mesh& reference, const ClosestPointQuery& tree,
                                    const ComparisonParams& params, Eigen::Vector3d* noseTipOut) {
  checkParams(params);
  checkMesh(reference, "reference");
  if (tree.faceCount() != reference.faceCount())
    throw InvalidInputError("frontalFaceRegion: the tree was built over another mesh (" +
                            std::to_string(tree.faceCount()) + " triangles, the reference has " +
                            std::to_string(reference.faceCount()) + ")");
  const Eigen::Vector3d tip = noseTip(reference, params.noseConeDeg);
  if (noseTipOut) *noseTipOut = tip;
  const Eigen::Vector3d axis = tip.normalized();
  const double radius2 = params.regionRadiusMm * params.regionRadiusMm;
  const double cosFacing = std::cos(deg2rad(params.maxFacingAngleDeg));
  const double tipDepth = tip.norm();
  const int n = static_cast<int>(reference.faceCount());
  std::vector<char> inside(n, 0);  // not vector<bool>: written from several threads
  cv::parallel_for_(cv::Range(0, n), [&](const cv::Range& range) {
    for (int f = range.start; f < range.end; ++f) {
      const Eigen::Vector3d c = centroid(reference, f);
      const double along = c.dot(axis);
      if (along <= 0 || (c - along * axis).squaredNorm() > radius2) continue;
      const Eigen::Vector3d toCamera = -c.normalized();
      if (tree.faceNormal(f).dot(toCamera) < cosFacing) continue;
      if (along - tipDepth > params.maxDepthBehindNoseTipMm) continue;
      if (!visibleFromCentreCamera(tree, c, params.visibilityToleranceMm)) continue;
      inside[f] = 1;
    }
  });
  // Keep the largest connected piece (triangles sharing a vertex): the face. What passed the rules but is not
  // attached to it (the front of an ear, a lock of hair) is dropped.
  std::vector<int> parent(reference.vertexCount());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&parent](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (int f = 0; f < n; ++f)
    if (inside[f])
      for (int k = 1; k < 3; ++k) parent[find(reference.F(f, k))] = find(reference.F(f, 0));
  std::vector<double> componentArea(reference.vertexCount(), 0.0);
  for (int f = 0; f < n; ++f)
    if (inside[f]) componentArea[find(reference.F(f, 0))] += tree.faceArea(f);
  const int face = static_cast<int>(std::max_element(componentArea.begin(), componentArea.end()) -
                                    componentArea.begin());
  if (!(componentArea[face] > 0))
    throw InvalidInputError("reference mesh: no triangle near the nose tip found at (" + std::to_string(tip.x()) +
                            ", " + std::to_string(tip.y()) + ", " + std::to_string(tip.z()) +
                            ") mm faces the centre camera: no frontal face region (is the mesh in the rig frame, mm, "
                            "the face looking toward -z?)");
  std::vector<bool> region(n, false);
  for (int f = 0; f < n; ++f) region[f] = inside[f] && find(reference.F(f, 0)) == face;
  return region;
}

std::vector<bool> frontalFaceRegion(const Mesh& reference, const ComparisonParams& params) {
  checkMesh(reference, "reference");
  const ClosestPointQuery tree(reference);
  return frontalFaceRegion(reference, tree, params);
}

SurfaceComparison compareSurfaces(const Mesh& reference, const Mesh& scan, const ComparisonParams& params) {
  auto log = logger("measure");
  const auto t0 = std::chrono::steady_clock::now();
  auto ms = [&t0] {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  checkParams(params);
  checkMesh(reference, "reference");
  checkMesh(scan, "scan");
  SurfaceComparison out;
  const ClosestPointQuery refTree(reference);
  const int nRef = static_cast<int>(reference.faceCount());
  std::vector<bool> region;
  if (params.region == CompareRegion::Face) {
    region = frontalFaceRegion(reference, refTree, params, &out.noseTipMm);
  } else {
    region.assign(nRef, true);
    try {
      out.noseTipMm = noseTip(reference, params.noseConeDeg);
    } catch (const InvalidInputError&) {
      // No face in front of the camera: the whole-mesh comparison does not need one; noseTipMm stays NaN.
    }
  }
  const double regionMs = ms();

  // 1. Scan -> reference over the scan's vertices that belong to a triangle.
  std::vector<char> used(scan.vertexCount(), 0);
  for (Eigen::Index f = 0; f < scan.faceCount(); ++f)
    for (int k = 0; k < 3; ++k) used[scan.F(f, k)] = 1;
  std::vector<int> rows;
  rows.reserve(scan.vertexCount());
  for (int i = 0; i < static_cast<int>(used.size()); ++i)
    if (used[i]) rows.push_back(i);
  std::vector<double> dist(rows.size(), -1.0);  // -1: over no region triangle
  cv::parallel_for_(cv::Range(0, static_cast<int>(rows.size())), [&](const cv::Range& range) {
    int hint = -1;  // consecutive vertices are usually neighbours: the previous face bounds the search
    for (int i = range.start; i < range.end; ++i) {
      const auto hit = refTree.closest(scan.V.row(rows[i]).transpose(), std::numeric_limits<double>::infinity(), hint);
      hint = hit.face;
      if (region[hit.face]) dist[i] = hit.distance;
    }
  });
  std::erase_if(dist, [](double d) { return d < 0; });
  if (dist.empty())
    throw InvalidInputError("scan mesh: none of its " + std::to_string(rows.size()) +
                            " vertices lies over the reference's " +
                            (params.region == CompareRegion::Face ? "frontal face region" : "surface") +
                            ": nothing to measure (are both meshes in the rig frame, mm?)");
  out.scanPoints = dist.size();
  double sum = 0, sum2 = 0;
  for (double d : dist) {
    sum += d;
    sum2 += d * d;
  }
  out.meanMm = sum / dist.size();
  out.rmsMm = std::sqrt(sum2 / dist.size());
  const std::size_t rank = static_cast<std::size_t>(std::ceil(0.95 * dist.size())) - 1;
  std::nth_element(dist.begin(), dist.begin() + rank, dist.end());
  out.p95Mm = dist[rank];
  out.maxMm = *std::max_element(dist.begin() + rank, dist.end());
  const double distanceMs = ms();

  // 2. Completeness: area-weighted samples of the region, visible from the centre camera, within the tolerance
  // of the scan. Sums per triangle, added up in order afterwards (the result does not depend on the threads).
  const ClosestPointQuery scanTree(scan);
  std::vector<double> seenArea(nRef, 0.0), coveredArea(nRef, 0.0);
  std::vector<int> seenSamples(nRef, 0);
  cv::parallel_for_(cv::Range(0, nRef), [&](const cv::Range& range) {
    int hint = -1;  // the scan face near the previous sample
    for (int f = range.start; f < range.end; ++f) {
      if (!region[f]) continue;
      const Eigen::Vector3d a = refTree.faceVertex(f, 0), b = refTree.faceVertex(f, 1), c = refTree.faceVertex(f, 2);
      const double area = refTree.faceArea(f);
      if (!(area > 0)) continue;
      // Seen from the front only: a back face of an open surface is not skin the camera can image.
      if (refTree.faceNormal(f).dot(-(a + b + c) / 3.0) <= 0) continue;
      const int k = std::max(1, static_cast<int>(std::ceil(std::sqrt(area * params.samplesPerMm2))));
      const double w = area / (static_cast<double>(k) * k);
      forEachSubTriangleCentroid(k, [&](double u, double v) {
        const Eigen::Vector3d p = a + u * (b - a) + v * (c - a);
        if (!visibleFromCentreCamera(refTree, p, params.visibilityToleranceMm)) return;
        ++seenSamples[f];
        seenArea[f] += w;
        const auto near = scanTree.closest(p, params.completenessToleranceMm, hint);
        if (near.face >= 0) {
          coveredArea[f] += w;
          hint = near.face;
        }
      });
    }
  });
  double seen = 0, covered = 0;
  for (int f = 0; f < nRef; ++f) {
    seen += seenArea[f];
    covered += coveredArea[f];
    out.referenceSamples += seenSamples[f];
  }
  if (!(seen > 0))
    throw InvalidInputError("reference mesh: the centre camera sees no part of the comparison region");
  out.regionAreaMm2 = seen;
  out.completeness = covered / seen;
  log->debug("compare: region {:.0f} ms, {} scan vertices {:.0f} ms, {} reference samples {:.0f} ms", regionMs,
             out.scanPoints, distanceMs - regionMs, out.referenceSamples, ms() - distanceMs);
  return out;
}

}  // namespace facebooth::measure
