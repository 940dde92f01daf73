// Quality checks of a deformed mesh: folded faces, the dihedral-angle change across seams, border rings.
#include "facebooth/deform/quality.hpp"

#include "facebooth/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <unordered_map>

namespace facebooth::deform {

namespace {

void checkRows(const Mesh& original, const MatX3d& deformedV) {
  if (deformedV.rows() != original.V.rows())
    throw InvalidInputError("deform: deformed positions have " + std::to_string(deformedV.rows()) +
                            " rows, the mesh has " + std::to_string(original.V.rows()) + " vertices");
}

std::vector<char> membership(const Mesh& mesh, const std::vector<int>& set) {
  std::vector<char> in(static_cast<std::size_t>(mesh.vertexCount()), 0);
  for (const int v : set) {
    if (v < 0 || v >= mesh.vertexCount())
      throw InvalidInputError("deform: vertex index " + std::to_string(v) + " is out of range (mesh has " +
                              std::to_string(mesh.vertexCount()) + " vertices)");
    in[static_cast<std::size_t>(v)] = 1;
  }
  return in;
}

// Calls f(a, b) for every face edge (each undirected edge once per face that has it).
template <class F>
void forEachFaceEdge(const Mesh& mesh, F&& f) {
  for (Eigen::Index t = 0; t < mesh.faceCount(); ++t)
    for (int i = 0; i < 3; ++i) f(mesh.F(t, i), mesh.F(t, (i + 1) % 3));
}

Eigen::Vector3d faceNormal(const MatX3d& V, const Mesh& mesh, Eigen::Index f) {
  const Eigen::Vector3d a = V.row(mesh.F(f, 0)), b = V.row(mesh.F(f, 1)), c = V.row(mesh.F(f, 2));
  return (b - a).cross(c - a);
}

// Signed dihedral angle (radians, 0 = flat, > 0 convex) across edge (a→b) of face f1, shared with face f2.
double signedDihedral(const MatX3d& V, const Mesh& mesh, Eigen::Index f1, Eigen::Index f2, int a, int b, bool& ok) {
  const Eigen::Vector3d n1 = faceNormal(V, mesh, f1), n2 = faceNormal(V, mesh, f2);
  const Eigen::Vector3d e = V.row(b) - V.row(a);
  const double l1 = n1.norm(), l2 = n2.norm(), le = e.norm();
  ok = l1 > 0 && l2 > 0 && le > 0;
  if (!ok) return 0;
  const Eigen::Vector3d u1 = n1 / l1, u2 = n2 / l2;
  return std::atan2(u1.cross(u2).dot(e / le), u1.dot(u2));
}

}  // namespace

std::vector<int> foldedFaces(const Mesh& original, const MatX3d& deformedV, double minAreaRatio) {
  checkRows(original, deformedV);
  if (!(minAreaRatio >= 0 && minAreaRatio < 1))
    throw InvalidInputError("deform: minAreaRatio must be in [0, 1) (got " + std::to_string(minAreaRatio) + ")");
  std::vector<int> out;
  for (Eigen::Index f = 0; f < original.faceCount(); ++f) {
    const Eigen::Vector3d n0 = faceNormal(original.V, original, f);
    const double a0 = n0.norm();
    if (!(a0 > 0)) continue;
    const Eigen::Vector3d n1 = faceNormal(deformedV, original, f);
    if (n0.dot(n1) <= 0 || n1.norm() < minAreaRatio * a0) out.push_back(static_cast<int>(f));
  }
  return out;
}

double maxDihedralChangeDeg(const Mesh& original, const MatX3d& deformedV, const std::vector<int>& vertices,
                            double minQuality, double minAreaFraction, std::array<int, 2>* worstEdge) {
  if (worstEdge) *worstEdge = {-1, -1};
  checkRows(original, deformedV);
  const std::vector<char> in = membership(original, vertices);
  // Faces whose angles are not judged (see the header): slivers and tiny faces of the original.
  std::vector<char> unjudged(static_cast<std::size_t>(original.faceCount()), 0);
  if (minQuality > 0 || minAreaFraction > 0) {
    std::vector<double> area2(static_cast<std::size_t>(original.faceCount()), -1.0), touching;
    for (Eigen::Index t = 0; t < original.faceCount(); ++t) {
      const int a = original.F(t, 0), b = original.F(t, 1), c = original.F(t, 2);
      if (!in[static_cast<std::size_t>(a)] && !in[static_cast<std::size_t>(b)] && !in[static_cast<std::size_t>(c)])
        continue;
      const Eigen::Vector3d p = original.V.row(a), q = original.V.row(b), r = original.V.row(c);
      const double a2 = (q - p).cross(r - p).norm();
      area2[static_cast<std::size_t>(t)] = a2;
      touching.push_back(a2);
      const double longest2 = std::max({(q - p).squaredNorm(), (r - q).squaredNorm(), (p - r).squaredNorm()});
      if (!(a2 > minQuality * longest2)) unjudged[static_cast<std::size_t>(t)] = 1;
    }
    if (!touching.empty() && minAreaFraction > 0) {
      std::nth_element(touching.begin(), touching.begin() + static_cast<std::ptrdiff_t>(touching.size() / 2),
                       touching.end());
      const double tiny = minAreaFraction * touching[touching.size() / 2];
      for (std::size_t t = 0; t < area2.size(); ++t)
        if (area2[t] >= 0 && !(area2[t] > tiny)) unjudged[t] = 1;
    }
  }
  // Undirected edge → the faces that have it (first two, and a count).
  struct EdgeFaces {
    Eigen::Index f[2] = {-1, -1};
    int a = 0, b = 0;  // directed as in face f[0]
    int count = 0;
  };
  std::unordered_map<std::uint64_t, EdgeFaces> edges;
  for (Eigen::Index t = 0; t < original.faceCount(); ++t) {
    for (int i = 0; i < 3; ++i) {
      const int a = original.F(t, i), b = original.F(t, (i + 1) % 3);
      if (!in[static_cast<std::size_t>(a)] && !in[static_cast<std::size_t>(b)]) continue;
      const std::uint64_t key =
          (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
      EdgeFaces& e = edges[key];
      if (e.count < 2) e.f[e.count] = t;
      if (e.count == 0) {
        e.a = a;
        e.b = b;
      }
      ++e.count;
    }
  }
  double worst = 0;
  for (const auto& [key, e] : edges) {
    if (e.count != 2) continue;
    if (unjudged[static_cast<std::size_t>(e.f[0])] || unjudged[static_cast<std::size_t>(e.f[1])]) continue;
    bool ok0 = false, ok1 = false;
    const double d0 = signedDihedral(original.V, original, e.f[0], e.f[1], e.a, e.b, ok0);
    const double d1 = signedDihedral(deformedV, original, e.f[0], e.f[1], e.a, e.b, ok1);
    if (!ok0 || !ok1) continue;
    double d = std::abs(d1 - d0);
    if (d > std::numbers::pi) d = 2 * std::numbers::pi - d;
    if (d > worst) {
      worst = d;
      if (worstEdge) *worstEdge = {std::min(e.a, e.b), std::max(e.a, e.b)};
    }
  }
  return worst * 180.0 / std::numbers::pi;
}

std::vector<int> innerBorder(const Mesh& mesh, const std::vector<int>& set) {
  const std::vector<char> in = membership(mesh, set);
  std::vector<char> mark(in.size(), 0);
  forEachFaceEdge(mesh, [&](int a, int b) {
    if (in[static_cast<std::size_t>(a)] != in[static_cast<std::size_t>(b)])
      mark[static_cast<std::size_t>(in[static_cast<std::size_t>(a)] ? a : b)] = 1;
  });
  std::vector<int> out;
  for (std::size_t v = 0; v < mark.size(); ++v)
    if (mark[v]) out.push_back(static_cast<int>(v));
  return out;
}

std::vector<int> outerBorder(const Mesh& mesh, const std::vector<int>& set) {
  const std::vector<char> in = membership(mesh, set);
  std::vector<char> mark(in.size(), 0);
  forEachFaceEdge(mesh, [&](int a, int b) {
    if (in[static_cast<std::size_t>(a)] != in[static_cast<std::size_t>(b)])
      mark[static_cast<std::size_t>(in[static_cast<std::size_t>(a)] ? b : a)] = 1;
  });
  std::vector<int> out;
  for (std::size_t v = 0; v < mark.size(); ++v)
    if (mark[v]) out.push_back(static_cast<int>(v));
  return out;
}

}  // namespace facebooth::deform
