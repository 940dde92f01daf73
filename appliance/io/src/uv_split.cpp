// Per-vertex UV copies for the writers of formats without per-corner UVs (PLY s,t; glTF).
#include "formats.hpp"

#include <cstdint>
#include <unordered_map>

namespace facebooth::io::detail {

PerVertexUvMesh splitAtUvSeams(const Mesh& mesh) {
  PerVertexUvMesh out;
  const bool uv = mesh.hasUV();
  if (!uv) {
    out.V = mesh.V;
    out.F = mesh.F;
    if (mesh.hasColors()) out.C = mesh.C;
    if (mesh.hasNormals()) out.N = mesh.N;
    out.source.resize(static_cast<std::size_t>(mesh.V.rows()));
    for (std::size_t i = 0; i < out.source.size(); ++i) out.source[i] = static_cast<int>(i);
    return out;
  }
  // Vertex i of the copy is vertex i of the mesh, with the UV of its first corner; each further
  // distinct (vertex, uv) pair (a seam) is appended. A mesh without seams keeps its vertex order,
  // and the first V.rows() vertices of the copy are always the mesh's own. Unreferenced vertices
  // get uv (0,0): no face samples the texture there.
  const Eigen::Index nv = mesh.V.rows();
  std::vector<int> uvOf(static_cast<std::size_t>(nv), -1);
  out.source.resize(static_cast<std::size_t>(nv));
  for (Eigen::Index v = 0; v < nv; ++v) out.source[static_cast<std::size_t>(v)] = static_cast<int>(v);
  std::unordered_map<std::uint64_t, int> extra;
  out.F.resize(mesh.F.rows(), 3);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = mesh.F(f, k), t = mesh.FTC(f, k);
      int& primary = uvOf[static_cast<std::size_t>(v)];
      if (primary < 0) primary = t;
      if (primary == t || mesh.TC.row(primary) == mesh.TC.row(t)) {
        out.F(f, k) = v;
        continue;
      }
      const std::uint64_t key = (std::uint64_t(std::uint32_t(v)) << 32) | std::uint32_t(t);
      auto [it, inserted] = extra.try_emplace(key, static_cast<int>(out.source.size()));
      if (inserted) {
        out.source.push_back(v);
        uvOf.push_back(t);
      }
      out.F(f, k) = it->second;
    }
  const auto n = static_cast<Eigen::Index>(out.source.size());
  out.V.resize(n, 3);
  out.UV.resize(n, 2);
  if (mesh.hasColors()) out.C.resize(n, 3);
  if (mesh.hasNormals()) out.N.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int s = out.source[static_cast<std::size_t>(i)];
    out.V.row(i) = mesh.V.row(s);
    const int t = uvOf[static_cast<std::size_t>(i)];
    out.UV.row(i) = t >= 0 ? Eigen::RowVector2d(mesh.TC.row(t)) : Eigen::RowVector2d(0, 0);
    if (out.C.rows()) out.C.row(i) = mesh.C.row(s);
    if (out.N.rows()) out.N.row(i) = mesh.N.row(s);
  }
  return out;
}

}  // namespace facebooth::io::detail
