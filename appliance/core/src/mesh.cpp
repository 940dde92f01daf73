#include "facebooth/core/mesh.hpp"

#include "facebooth/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace facebooth {

Aabb bounds(const Mesh& mesh) {
  if (mesh.V.rows() == 0) throw InvalidInputError("bounds of an empty mesh");
  return {mesh.V.colwise().minCoeff().transpose(), mesh.V.colwise().maxCoeff().transpose()};
}

std::vector<double> openEdgeLoopLengths(const Mesh& mesh) {
  // Every face's edges as (smaller, larger) vertex index keys; a key listed once is an edge of one face.
  std::vector<std::uint64_t> edges;
  edges.reserve(static_cast<std::size_t>(mesh.F.rows()) * 3);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::uint32_t>(mesh.F(f, k)), b = static_cast<std::uint32_t>(mesh.F(f, (k + 1) % 3));
      edges.push_back((static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  // The open edges' vertices joined into loops (union-find), each loop's edge lengths summed.
  const auto nv = static_cast<std::size_t>(mesh.V.rows());
  std::vector<std::size_t> parent(nv);
  for (std::size_t v = 0; v < nv; ++v) parent[v] = v;
  const auto root = [&](std::size_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  std::vector<std::pair<std::size_t, std::size_t>> open;
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) {
      const std::size_t a = edges[i] >> 32, b = edges[i] & 0xffffffffu;
      open.emplace_back(a, b);
      parent[root(a)] = root(b);
    }
    i = j;
  }
  std::vector<double> loop(nv, 0.0), length(nv, 0.0);
  for (const auto& [a, b] : open)
    loop[root(a)] += (mesh.V.row(static_cast<Eigen::Index>(a)) - mesh.V.row(static_cast<Eigen::Index>(b))).norm();
  for (const auto& [a, b] : open) length[a] = length[b] = loop[root(a)];
  return length;
}

MatX3d vertexNormals(const Mesh& mesh) {
  MatX3d n = MatX3d::Zero(mesh.V.rows(), 3);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0));
    const Eigen::Vector3d b = mesh.V.row(mesh.F(f, 1));
    const Eigen::Vector3d c = mesh.V.row(mesh.F(f, 2));
    const Eigen::Vector3d fn = (b - a).cross(c - a);  // length = 2·area: area weighting for free
    for (int k = 0; k < 3; ++k) n.row(mesh.F(f, k)) += fn.transpose();
  }
  for (Eigen::Index i = 0; i < n.rows(); ++i) {
    const double len = n.row(i).norm();
    if (len > 0) n.row(i) /= len;
  }
  return n;
}

double surfaceArea(const Mesh& mesh) {
  double area = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0));
    const Eigen::Vector3d b = mesh.V.row(mesh.F(f, 1));
    const Eigen::Vector3d c = mesh.V.row(mesh.F(f, 2));
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

void validate(const Mesh& mesh) {
  const Eigen::Index nv = mesh.V.rows();
  if (nv == 0) throw InvalidInputError("mesh has no vertices");
  if (mesh.F.rows() == 0) throw InvalidInputError("mesh has no faces");
  for (Eigen::Index i = 0; i < nv; ++i)
    if (!mesh.V.row(i).allFinite())
      throw InvalidInputError("vertex " + std::to_string(i) + " has a non-finite coordinate (NaN or inf)");
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= nv)
    throw InvalidInputError("a face refers to a vertex index outside 0.." + std::to_string(nv - 1));
  if (mesh.TC.rows() > 0) {
    if (mesh.FTC.rows() != mesh.F.rows())
      throw InvalidInputError("texture-corner table has " + std::to_string(mesh.FTC.rows()) + " rows, faces " +
                              std::to_string(mesh.F.rows()));
    if (mesh.FTC.minCoeff() < 0 || mesh.FTC.maxCoeff() >= mesh.TC.rows())
      throw InvalidInputError("a face refers to a texture coordinate outside the table");
    if (!mesh.TC.allFinite()) throw InvalidInputError("texture coordinates contain NaN or inf");
  }
  if (mesh.C.rows() != 0 && mesh.C.rows() != nv)
    throw InvalidInputError("colour table has " + std::to_string(mesh.C.rows()) + " rows, vertices " + std::to_string(nv));
  if (mesh.N.rows() != 0 && mesh.N.rows() != nv)
    throw InvalidInputError("normal table has " + std::to_string(mesh.N.rows()) + " rows, vertices " + std::to_string(nv));
  if (!mesh.texture.empty() && mesh.texture.type() != CV_8UC3)
    throw InvalidInputError("texture must be an 8-bit RGB image");
}

void transform(Mesh& mesh, const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double s) {
  mesh.V = ((s * mesh.V * R.transpose()).rowwise() + t.transpose()).eval();
  if (mesh.N.rows() > 0) mesh.N = (mesh.N * R.transpose()).eval();
}

}  // namespace facebooth
