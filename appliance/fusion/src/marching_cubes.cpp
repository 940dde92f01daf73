// Marching cubes: the case table (built from the cube's faces) and the dense-grid extraction.
#include "facebooth/fusion/marching_cubes.hpp"

#include "mc_table.hpp"

#include "facebooth/core/error.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <string>

namespace facebooth::fusion {
namespace detail {

const std::array<std::array<int, 2>, 12> kEdgeCorners = {{{0, 1},
                                                          {2, 3},
                                                          {4, 5},
                                                          {6, 7},  // along x
                                                          {0, 2},
                                                          {1, 3},
                                                          {4, 6},
                                                          {5, 7},  // along y
                                                          {0, 4},
                                                          {1, 5},
                                                          {2, 6},
                                                          {3, 7}}};  // along z
const std::array<int, 12> kEdgeAxis = {0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2};

namespace {

Eigen::Vector3d cornerOffset(int c) { return Eigen::Vector3d(c & 1, (c >> 1) & 1, (c >> 2) & 1); }

// Why generated rather than typed in: the classic 256-row table is easy to mistype and some published copies resolve
// face ambiguities inconsistently (cracks between cells). Here every cube face is cut by one rule that depends only
// on the face's four values (each negative corner is cut off on its own), so the two cells sharing a face always
// cut it alike; the cuts chain into closed loops on the cube's surface, each triangulated as a fan.
McTable buildTable() {
  int edgeOf[8][8];
  for (auto& row : edgeOf)
    for (int& e : row) e = -1;
  for (int e = 0; e < 12; ++e) {
    edgeOf[kEdgeCorners[e][0]][kEdgeCorners[e][1]] = e;
    edgeOf[kEdgeCorners[e][1]][kEdgeCorners[e][0]] = e;
  }
  McTable table;
  for (int m = 0; m < 256; ++m) {
    auto negative = [m](int c) { return ((m >> c) & 1) != 0; };
    std::array<std::vector<int>, 12> adj;
    // Pairs of crossing edges on a common ambiguous face that are not cut together there: a triangle edge between
    // them could be made by the neighbouring cell as well (an edge with four faces), so no diagonal may join them.
    bool banned[12][12] = {};
    for (int a = 0; a < 3; ++a)
      for (int s = 0; s < 2; ++s) {
        const int u = (a + 1) % 3, v = (a + 2) % 3;
        const int bits[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        int q[4], fe[4];
        for (int i = 0; i < 4; ++i) q[i] = (s << a) | (bits[i][0] << u) | (bits[i][1] << v);
        for (int i = 0; i < 4; ++i) fe[i] = edgeOf[q[i]][q[(i + 1) % 4]];
        int crossings = 0;
        for (int i = 0; i < 4; ++i) crossings += negative(q[i]) != negative(q[(i + 1) % 4]);
        auto link = [&adj](int e1, int e2) {
          adj[e1].push_back(e2);
          adj[e2].push_back(e1);
        };
        if (crossings == 2) {
          int found[2], n = 0;
          for (int i = 0; i < 4; ++i)
            if (negative(q[i]) != negative(q[(i + 1) % 4])) found[n++] = fe[i];
          link(found[0], found[1]);
        } else if (crossings == 4) {
          for (int k = 0; k < 4; ++k)
            if (negative(q[k])) link(fe[(k + 3) % 4], fe[k]);  // the two edges at corner q[k]
          for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) banned[fe[i]][fe[j]] = true;
        }
      }
    std::array<bool, 12> used{};
    for (int start = 0; start < 12; ++start) {
      if (used[start] || adj[start].empty()) continue;
      std::vector<int> loop{start};
      used[start] = true;
      int prev = start, cur = adj[start][0];
      while (cur != start) {
        loop.push_back(cur);
        used[cur] = true;
        const int next = adj[cur][0] == prev ? adj[cur][1] : adj[cur][0];
        prev = cur;
        cur = next;
      }
      // Orientation: the loop's (Newell) normal must point from its negative corners to its positive ones.
      Eigen::Vector3d g = Eigen::Vector3d::Zero(), n = Eigen::Vector3d::Zero();
      std::vector<Eigen::Vector3d> mid;
      for (int e : loop) {
        const int c0 = kEdgeCorners[e][0], c1 = kEdgeCorners[e][1];
        g += negative(c0) ? cornerOffset(c1) - cornerOffset(c0) : cornerOffset(c0) - cornerOffset(c1);
        mid.push_back(0.5 * (cornerOffset(c0) + cornerOffset(c1)));
      }
      for (std::size_t i = 0; i < mid.size(); ++i) n += mid[i].cross(mid[(i + 1) % mid.size()]);
      if (n.dot(g) < 0) std::reverse(loop.begin() + 1, loop.end());
      // A fan from the first apex whose diagonals avoid banned pairs (one exists for every case: checked by the
      // random-field test, which would find an edge with four faces otherwise).
      const std::size_t len = loop.size();
      std::size_t apex = 0;
      for (std::size_t a = 0; a < len; ++a) {
        bool ok = true;
        for (std::size_t i = 2; i + 1 < len && ok; ++i) ok = !banned[loop[a]][loop[(a + i) % len]];
        if (ok) {
          apex = a;
          break;
        }
      }
      std::rotate(loop.begin(), loop.begin() + long(apex), loop.end());
      for (std::size_t i = 1; i + 1 < len; ++i)
        table.triangles[m].push_back({std::uint8_t(loop[0]), std::uint8_t(loop[i]), std::uint8_t(loop[i + 1])});
    }
  }
  return table;
}

}  // namespace

const McTable& mcTable() {
  static const McTable table = buildTable();
  return table;
}

}  // namespace detail

Mesh marchingCubes(const DenseGrid& grid) {
  if (grid.nx < 0 || grid.ny < 0 || grid.nz < 0 ||
      grid.values.size() != std::size_t(grid.nx) * std::size_t(grid.ny) * std::size_t(grid.nz))
    throw InvalidInputError("marchingCubes: values has " + std::to_string(grid.values.size()) + " entries, the grid " +
                            std::to_string(grid.nx) + "x" + std::to_string(grid.ny) + "x" + std::to_string(grid.nz));
  if (!(grid.spacing > 0)) throw InvalidInputError("marchingCubes: spacing must be positive");
  const auto& table = detail::mcTable();
  const long nx = grid.nx, ny = grid.ny, nz = grid.nz;
  auto index = [&](long i, long j, long k) { return i + nx * (j + ny * k); };
  std::vector<int> edgeVertex(3 * grid.values.size(), -1);
  std::vector<Eigen::Vector3d> verts;
  for (long k = 0; k < nz; ++k)
    for (long j = 0; j < ny; ++j)
      for (long i = 0; i < nx; ++i) {
        const float v0 = grid.values[index(i, j, k)];
        if (std::isnan(v0)) continue;
        const long nb[3][3] = {{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}};
        for (int a = 0; a < 3; ++a) {
          if (nb[a][0] >= nx || nb[a][1] >= ny || nb[a][2] >= nz) continue;
          const float v1 = grid.values[index(nb[a][0], nb[a][1], nb[a][2])];
          if (std::isnan(v1) || (v0 < 0) == (v1 < 0)) continue;
          const double t = double(v0) / (double(v0) - double(v1));
          Eigen::Vector3d p{double(i), double(j), double(k)};
          p[a] += t;
          edgeVertex[3 * index(i, j, k) + a] = int(verts.size());
          verts.push_back(grid.origin + grid.spacing * p);
        }
      }
  std::vector<Eigen::Vector3i> faces;
  for (long k = 0; k + 1 < nz; ++k)
    for (long j = 0; j + 1 < ny; ++j)
      for (long i = 0; i + 1 < nx; ++i) {
        int m = 0;
        bool ok = true;
        long node[8];
        for (int c = 0; c < 8 && ok; ++c) {
          node[c] = index(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          const float v = grid.values[node[c]];
          ok = !std::isnan(v);
          if (v < 0) m |= 1 << c;
        }
        if (!ok || m == 0 || m == 255) continue;
        for (const auto& tri : table.triangles[m]) {
          Eigen::Vector3i f;
          for (int t = 0; t < 3; ++t) {
            const int e = tri[t];
            f[t] = edgeVertex[3 * node[detail::kEdgeCorners[e][0]] + detail::kEdgeAxis[e]];
          }
          faces.push_back(f);
        }
      }
  Mesh mesh;
  mesh.V.resize(Eigen::Index(verts.size()), 3);
  for (std::size_t i = 0; i < verts.size(); ++i) mesh.V.row(Eigen::Index(i)) = verts[i].transpose();
  mesh.F.resize(Eigen::Index(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i) mesh.F.row(Eigen::Index(i)) = faces[i].transpose();
  return mesh;
}

}  // namespace facebooth::fusion
