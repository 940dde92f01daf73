// The common checks every reader's output goes through (rules in mesh_io.hpp).
#include "facebooth/core/error.hpp"
#include "formats.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <unordered_set>
#include <utility>

namespace facebooth::io::detail {

namespace {

constexpr Eigen::Index kMinFacesForGarbageRule = 8;
constexpr double kMaxNonManifoldEdgeShare = 0.5;
constexpr double kMaxBoundaryEdgeShare = 0.9;

struct EdgeCounts {
  std::size_t edges = 0, boundary = 0, nonManifold = 0;
};

EdgeCounts countEdges(const MatX3i& F) {
  std::vector<std::uint64_t> keys;
  keys.reserve(static_cast<std::size_t>(F.rows()) * 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      auto a = static_cast<std::uint32_t>(F(f, k)), b = static_cast<std::uint32_t>(F(f, (k + 1) % 3));
      if (a > b) std::swap(a, b);
      keys.push_back((std::uint64_t{a} << 32) | b);
    }
  std::sort(keys.begin(), keys.end());
  EdgeCounts c;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    ++c.edges;
    if (j - i == 1) ++c.boundary;
    if (j - i > 2) ++c.nonManifold;
    i = j;
  }
  return c;
}

struct TripleHash {
  std::size_t operator()(const std::array<std::uint64_t, 3>& v) const {
    return static_cast<std::size_t>((v[0] * 0x9E3779B97F4A7C15ull) ^ (v[1] * 0xC2B2AE3D27D4EB4Full) ^ v[2]);
  }
};

void keepRows(Mesh& mesh, const std::vector<Eigen::Index>& keep) {
  const auto n = static_cast<Eigen::Index>(keep.size());
  MatX3i F(n, 3);
  MatX3i FTC(mesh.FTC.rows() > 0 ? n : 0, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    F.row(i) = mesh.F.row(keep[i]);
    if (FTC.rows() > 0) FTC.row(i) = mesh.FTC.row(keep[i]);
  }
  mesh.F = std::move(F);
  mesh.FTC = std::move(FTC);
}

}  // namespace

void checkAndClean(const fs::path& path, Mesh& mesh, ReadReport& report) {
  const Eigen::Index nv = mesh.V.rows();
  if (nv == 0) throw FileError(path, "no vertices");
  if (mesh.F.rows() == 0) throw FileError(path, "zero faces (a point cloud or an empty mesh is not a usable scan)");
  for (Eigen::Index i = 0; i < nv; ++i)
    if (!mesh.V.row(i).allFinite())
      throw FileError(path, "vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or inf)");
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (mesh.F(f, k) < 0 || mesh.F(f, k) >= nv)
        throw FileError(path, "face " + std::to_string(f) + " refers to vertex " + std::to_string(mesh.F(f, k)) +
                                  ", outside 0.." + std::to_string(nv - 1));
  if (mesh.TC.rows() > 0) {
    if (!mesh.TC.allFinite()) throw FileError(path, "texture coordinates contain NaN or inf");
    if (mesh.FTC.rows() != mesh.F.rows() || mesh.FTC.minCoeff() < 0 || mesh.FTC.maxCoeff() >= mesh.TC.rows())
      throw FileError(path, "a face refers to a texture coordinate outside the table");
  }
  if (mesh.N.rows() > 0 && !mesh.N.allFinite()) {
    report.warnings.push_back("normals contain NaN or inf; normals dropped");
    mesh.N.resize(0, 3);
  }

  // Degenerate and duplicate faces.
  std::vector<Eigen::Index> keep;
  keep.reserve(static_cast<std::size_t>(mesh.F.rows()));
  std::unordered_set<std::array<std::uint64_t, 3>, TripleHash> seen;
  seen.reserve(static_cast<std::size_t>(mesh.F.rows()) * 2);
  std::size_t degenerate = 0, duplicate = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    std::array<std::uint64_t, 3> v{static_cast<std::uint64_t>(mesh.F(f, 0)), static_cast<std::uint64_t>(mesh.F(f, 1)),
                                   static_cast<std::uint64_t>(mesh.F(f, 2))};
    if (v[0] == v[1] || v[1] == v[2] || v[0] == v[2]) {
      ++degenerate;
      continue;
    }
    std::sort(v.begin(), v.end());
    if (!seen.insert(v).second) {
      ++duplicate;
      continue;
    }
    keep.push_back(f);
  }
  if (degenerate + duplicate > 0) {
    keepRows(mesh, keep);
    report.removedDegenerateFaces = degenerate;
    report.removedDuplicateFaces = duplicate;
    if (degenerate)
      report.warnings.push_back("removed " + std::to_string(degenerate) + " degenerate faces (a vertex repeated)");
    if (duplicate) report.warnings.push_back("removed " + std::to_string(duplicate) + " duplicate faces");
  }
  if (mesh.F.rows() == 0) throw FileError(path, "zero faces left after removing degenerate and duplicate faces");

  if (mesh.F.rows() >= kMinFacesForGarbageRule) {
    const EdgeCounts e = countEdges(mesh.F);
    const double nonManifoldShare = double(e.nonManifold) / double(e.edges);
    const double boundaryShare = double(e.boundary) / double(e.edges);
    if (nonManifoldShare > kMaxNonManifoldEdgeShare)
      throw FileError(path, "non-manifold garbage: " + std::to_string(e.nonManifold) + " of " +
                                std::to_string(e.edges) + " edges are shared by more than two faces");
    if (boundaryShare > kMaxBoundaryEdgeShare)
      throw FileError(path, "not a connected surface (triangle soup): " + std::to_string(e.boundary) + " of " +
                                std::to_string(e.edges) + " edges belong to a single face");
    if (e.nonManifold > 0)
      report.warnings.push_back(std::to_string(e.nonManifold) +
                                " non-manifold edges (shared by more than two faces) kept");
  }
}

}  // namespace facebooth::io::detail
