// Region figures (region_figures.hpp): areas, the prism volume between two surfaces of one topology, displacements.
#include "facebooth/measure/region_figures.hpp"

#include "facebooth/core/error.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

namespace facebooth::measure {

namespace {

double tetVolume(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& p2,
                 const Eigen::Vector3d& p3) {
  return (p1 - p0).cross(p2 - p0).dot(p3 - p0) / 6.0;
}

double triangleArea(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return 0.5 * (b - a).cross(c - a).norm();
}

void checkEdited(const Mesh& original, const MatX3d& editedV, const char* who) {
  if (editedV.rows() != original.V.rows())
    throw InvalidInputError(std::string(who) + ": the edited mesh has " + std::to_string(editedV.rows()) +
                            " vertices, the original " + std::to_string(original.V.rows()) +
                            " (an edit keeps the topology)");
  if (!editedV.allFinite()) throw InvalidInputError(std::string(who) + ": the edited vertices are not all finite");
}

}  // namespace

double prismVolumeMm3(const Eigen::Vector3d& a0, const Eigen::Vector3d& b0, const Eigen::Vector3d& c0,
                      const Eigen::Vector3d& a1, const Eigen::Vector3d& b1, const Eigen::Vector3d& c1, int ia, int ib,
                      int ic) {
  struct Corner {
    int index;
    const Eigen::Vector3d* bottom;
    const Eigen::Vector3d* top;
  };
  std::array<Corner, 3> c = {Corner{ia, &a0, &a1}, Corner{ib, &b0, &b1}, Corner{ic, &c0, &c1}};
  // Sort by vertex index, tracking the permutation's parity: an odd permutation reverses the bottom's winding.
  int swaps = 0;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2 - i; ++j)
      if (c[j].index > c[j + 1].index) {
        std::swap(c[j], c[j + 1]);
        ++swaps;
      }
  const Eigen::Vector3d &i0 = *c[0].bottom, &j0 = *c[1].bottom, &k0 = *c[2].bottom;
  const Eigen::Vector3d &i1 = *c[0].top, &j1 = *c[1].top, &k1 = *c[2].top;
  const double v = tetVolume(i0, j0, k0, i1) + tetVolume(j0, k0, i1, j1) + tetVolume(k0, i1, j1, k1);
  return (swaps % 2 == 0) ? v : -v;
}

RegionFigures regionFigures(const Mesh& original, const MatX3d& editedV, std::span<const int> region) {
  validate(original);
  checkEdited(original, editedV, "regionFigures");
  const Eigen::Index nv = original.V.rows();
  std::vector<char> in(static_cast<std::size_t>(nv), 0);
  for (int v : region) {
    if (v < 0 || v >= nv)
      throw InvalidInputError("regionFigures: the region names vertex " + std::to_string(v) + ", the mesh has " +
                              std::to_string(nv));
    in[static_cast<std::size_t>(v)] = 1;
  }
  RegionFigures r;
  for (char c : in) r.vertexCount += c;
  if (r.vertexCount == 0) return r;

  const MatX3d n0 = vertexNormals(original);
  std::vector<double> weight(static_cast<std::size_t>(nv), 0.0);
  double areaBefore = 0, areaAfter = 0, volume = 0;
  for (Eigen::Index f = 0; f < original.F.rows(); ++f) {
    const int a = original.F(f, 0), b = original.F(f, 1), c = original.F(f, 2);
    if (!in[static_cast<std::size_t>(a)] || !in[static_cast<std::size_t>(b)] || !in[static_cast<std::size_t>(c)])
      continue;
    ++r.faceCount;
    const Eigen::Vector3d a0 = original.V.row(a).transpose(), b0 = original.V.row(b).transpose(),
                          c0 = original.V.row(c).transpose();
    const Eigen::Vector3d a1 = editedV.row(a).transpose(), b1 = editedV.row(b).transpose(),
                          c1 = editedV.row(c).transpose();
    const double A0 = triangleArea(a0, b0, c0);
    areaBefore += A0;
    areaAfter += triangleArea(a1, b1, c1);
    // Unmoved prisms add exactly 0 (skipping them keeps the identity exact whatever the rounding of the tets).
    if (a0 != a1 || b0 != b1 || c0 != c1) volume += prismVolumeMm3(a0, b0, c0, a1, b1, c1, a, b, c);
    for (int v : {a, b, c}) weight[static_cast<std::size_t>(v)] += A0 / 3.0;
  }
  double wSum = 0, dSum = 0, nSum = 0;
  for (Eigen::Index v = 0; v < nv; ++v) {
    if (!in[static_cast<std::size_t>(v)]) continue;
    const Eigen::Vector3d d = (editedV.row(v) - original.V.row(v)).transpose();
    const double len = d.norm();
    r.maxDisplacementMm = std::max(r.maxDisplacementMm, len);
    const double w = weight[static_cast<std::size_t>(v)];
    wSum += w;
    dSum += w * len;
    nSum += w * d.dot(n0.row(v).transpose());
  }
  r.areaBeforeCm2 = areaBefore / 100.0;
  r.areaAfterCm2 = areaAfter / 100.0;
  r.areaChangeCm2 = (areaAfter - areaBefore) / 100.0;
  r.volumeMl = volume / 1000.0;
  if (wSum > 0) {
    r.meanDisplacementMm = dSum / wSum;
    r.meanNormalDisplacementMm = nSum / wSum;
  }
  return r;
}

}  // namespace facebooth::measure
