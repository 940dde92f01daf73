// Mesh cleanup: components, non-manifold vertex splitting, boundary loops and hole filling (Liepa 2003 style).
#include "facebooth/fusion/mesh_cleanup.hpp"

#include "facebooth/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <numeric>
#include <span>
#include <string>
#include <unordered_map>
#include <unordered_set>

namespace facebooth::fusion {
namespace {

struct HalfEdge {
  std::uint64_t key;  // (min vertex << 32) | max vertex
  int face;
  int corner;    // the face corner the half-edge starts at (0..2)
  bool forward;  // the face goes min -> max
};

std::uint64_t edgeKey(int a, int b) {
  const auto lo = std::uint64_t(std::min(a, b)), hi = std::uint64_t(std::max(a, b));
  return (lo << 32) | hi;
}

// All half-edges sorted by undirected edge.
std::vector<HalfEdge> halfEdges(const Mesh& mesh) {
  std::vector<HalfEdge> he;
  he.reserve(std::size_t(mesh.F.rows()) * 3);
  for (int f = 0; f < int(mesh.F.rows()); ++f)
    for (int c = 0; c < 3; ++c) {
      const int a = mesh.F(f, c), b = mesh.F(f, (c + 1) % 3);
      he.push_back({edgeKey(a, b), f, c, a < b});
    }
  std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) { return x.key < y.key; });
  return he;
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// Union-find over face corners (3f + c): corners of one vertex are joined when their faces share an edge at it.
// Returns the number of edges with more than two faces (those are not joined).
std::size_t fanCorners(const Mesh& mesh, const std::vector<HalfEdge>& he, UnionFind& uf) {
  std::size_t nonManifold = 0;
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    if (j - i == 2) {
      const HalfEdge &x = he[i], &y = he[i + 1];
      const int xa = 3 * x.face + x.corner, xb = 3 * x.face + (x.corner + 1) % 3;
      const int ya = 3 * y.face + y.corner, yb = 3 * y.face + (y.corner + 1) % 3;
      if (mesh.F(x.face, x.corner) == mesh.F(y.face, y.corner)) {  // same direction (inconsistent orientation)
        uf.unite(xa, ya);
        uf.unite(xb, yb);
      } else {
        uf.unite(xa, yb);
        uf.unite(xb, ya);
      }
    } else if (j - i > 2) {
      ++nonManifold;
    }
    i = j;
  }
  return nonManifold;
}

// Keeps the faces with keep[f]; drops unused vertices (V, C, N rows follow; TC stays, FTC follows F).
void keepFaces(Mesh& mesh, const std::vector<char>& keep) {
  std::vector<int> remap(std::size_t(mesh.V.rows()), -1);
  int nf = 0, nv = 0;
  for (int f = 0; f < int(mesh.F.rows()); ++f)
    if (keep[f]) {
      ++nf;
      for (int c = 0; c < 3; ++c)
        if (remap[mesh.F(f, c)] < 0) remap[mesh.F(f, c)] = 0;
    }
  for (int& r : remap)
    if (r == 0) r = nv++;
  // Vertices keep their relative order.
  Mesh out;
  out.V.resize(nv, 3);
  if (mesh.hasColors()) out.C.resize(nv, 3);
  if (mesh.hasNormals()) out.N.resize(nv, 3);
  for (int v = 0; v < int(mesh.V.rows()); ++v)
    if (remap[v] >= 0) {
      out.V.row(remap[v]) = mesh.V.row(v);
      if (mesh.hasColors()) out.C.row(remap[v]) = mesh.C.row(v);
      if (mesh.hasNormals()) out.N.row(remap[v]) = mesh.N.row(v);
    }
  out.F.resize(nf, 3);
  const bool uv = mesh.hasUV();
  if (uv) out.FTC.resize(nf, 3);
  for (int f = 0, k = 0; f < int(mesh.F.rows()); ++f)
    if (keep[f]) {
      for (int c = 0; c < 3; ++c) out.F(k, c) = remap[mesh.F(f, c)];
      if (uv) out.FTC.row(k) = mesh.FTC.row(f);
      ++k;
    }
  mesh.V = std::move(out.V);
  mesh.F = std::move(out.F);
  mesh.C = std::move(out.C);
  mesh.N = std::move(out.N);
  if (uv) mesh.FTC = std::move(out.FTC);
}

double angleAt(const Eigen::Vector3d& prev, const Eigen::Vector3d& cur, const Eigen::Vector3d& next) {
  const Eigen::Vector3d a = prev - cur, b = next - cur;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// One hole's patch: triangles over global vertex ids; ids ≥ firstNew index `extra`.
struct Patch {
  int firstNew;
  std::vector<Eigen::Vector3d> extra;
  std::vector<Eigen::Vector3i> tris;
};

// The closed loops of boundary half-edges a -> b (as their faces traverse them), each walked from an arbitrary
// start; an open chain (only at non-manifold configurations) is left out.
std::vector<std::vector<int>> walkBoundary(std::unordered_multimap<int, int> next) {
  std::vector<std::vector<int>> loops;
  while (!next.empty()) {
    auto it = next.begin();
    const int start = it->first;
    std::vector<int> loop{start};
    int cur = it->second;
    next.erase(it);
    while (cur != start) {
      loop.push_back(cur);
      auto nit = next.find(cur);
      if (nit == next.end()) break;
      cur = nit->second;
      next.erase(nit);
    }
    if (cur == start) loops.push_back(std::move(loop));
  }
  return loops;
}

}  // namespace

MeshTopology topology(const Mesh& mesh) {
  MeshTopology t;
  const auto he = halfEdges(mesh);
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    ++t.edges;
    if (j - i == 1) ++t.boundaryEdges;
    if (j - i > 2) ++t.nonManifoldEdges;
    if (j - i == 2 && he[i].forward == he[i + 1].forward) ++t.inconsistentEdges;
    i = j;
  }
  UnionFind uf(he.size());
  fanCorners(mesh, he, uf);
  std::vector<int> firstRoot(std::size_t(mesh.V.rows()), -1);
  std::vector<char> counted(std::size_t(mesh.V.rows()), 0);
  for (int f = 0; f < int(mesh.F.rows()); ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = mesh.F(f, c), r = uf.find(3 * f + c);
      if (firstRoot[v] < 0)
        firstRoot[v] = r;
      else if (firstRoot[v] != r && !counted[v]) {
        counted[v] = 1;
        ++t.nonManifoldVertices;
      }
    }
  t.boundaryLoops = boundaryLoops(mesh).size();
  return t;
}

std::size_t keepLargestComponents(Mesh& mesh, double minFraction) {
  if (mesh.F.rows() == 0) return 0;
  UnionFind uf(std::size_t(mesh.V.rows()));
  for (int f = 0; f < int(mesh.F.rows()); ++f) {
    uf.unite(mesh.F(f, 0), mesh.F(f, 1));
    uf.unite(mesh.F(f, 0), mesh.F(f, 2));
  }
  std::vector<std::size_t> size(std::size_t(mesh.V.rows()), 0);  // faces per root vertex
  for (int f = 0; f < int(mesh.F.rows()); ++f) ++size[std::size_t(uf.find(mesh.F(f, 0)))];
  const std::size_t largest = *std::max_element(size.begin(), size.end());
  std::size_t removed = 0;
  int largestRoot = -1;
  std::vector<char> keepRoot(size.size(), 0);
  for (std::size_t r = 0; r < size.size(); ++r) {
    if (size[r] == 0) continue;
    if (size[r] == largest && largestRoot < 0) {
      largestRoot = int(r);
      keepRoot[r] = 1;
    } else if (minFraction < 1.0 && double(size[r]) >= minFraction * double(largest)) {
      keepRoot[r] = 1;
    } else {
      ++removed;
    }
  }
  if (removed == 0) return 0;
  std::vector<char> keep(std::size_t(mesh.F.rows()));
  for (int f = 0; f < int(mesh.F.rows()); ++f) keep[f] = keepRoot[std::size_t(uf.find(mesh.F(f, 0)))];
  keepFaces(mesh, keep);
  return removed;
}

std::size_t splitNonManifoldVertices(Mesh& mesh) {
  const auto he = halfEdges(mesh);
  UnionFind uf(he.size());
  if (const std::size_t bad = fanCorners(mesh, he, uf); bad > 0)
    throw InvalidInputError("splitNonManifoldVertices: " + std::to_string(bad) + " edges have more than two faces");
  const int nv = int(mesh.V.rows());
  std::vector<int> firstRoot(std::size_t(nv), -1);
  std::unordered_map<std::uint64_t, int> copyOf;  // (vertex, root) -> new vertex
  std::vector<int> sources;                       // original vertex of each new one
  std::unordered_set<int> split;
  for (int f = 0; f < int(mesh.F.rows()); ++f)
    for (int c = 0; c < 3; ++c) {
      const int v = mesh.F(f, c), r = uf.find(3 * f + c);
      if (firstRoot[v] < 0) firstRoot[v] = r;
      if (firstRoot[v] == r) continue;
      const std::uint64_t key = (std::uint64_t(v) << 32) | std::uint64_t(r);
      auto [it, inserted] = copyOf.emplace(key, nv + int(sources.size()));
      if (inserted) {
        sources.push_back(v);
        split.insert(v);
      }
      mesh.F(f, c) = it->second;
    }
  if (sources.empty()) return 0;
  const Eigen::Index n0 = nv, n1 = nv + Eigen::Index(sources.size());
  mesh.V.conservativeResize(n1, 3);
  const bool colours = mesh.C.rows() == n0, normals = mesh.N.rows() == n0;
  if (colours) mesh.C.conservativeResize(n1, 3);
  if (normals) mesh.N.conservativeResize(n1, 3);
  for (std::size_t i = 0; i < sources.size(); ++i) {
    mesh.V.row(n0 + Eigen::Index(i)) = mesh.V.row(sources[i]);
    if (colours) mesh.C.row(n0 + Eigen::Index(i)) = mesh.C.row(sources[i]);
    if (normals) mesh.N.row(n0 + Eigen::Index(i)) = mesh.N.row(sources[i]);
  }
  return split.size();
}

std::vector<std::vector<int>> boundaryLoops(const Mesh& mesh) {
  const auto he = halfEdges(mesh);
  std::unordered_multimap<int, int> next;  // boundary half-edge a -> b as the face traverses it
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    if (j - i == 1) {
      const int a = mesh.F(he[i].face, he[i].corner), b = mesh.F(he[i].face, (he[i].corner + 1) % 3);
      next.emplace(a, b);
    }
    i = j;
  }
  return walkBoundary(std::move(next));
}

std::size_t fillHoles(Mesh& mesh, double maxDiameterMm, int fairingIterations, std::size_t* openLoops) {
  auto loops = boundaryLoops(mesh);
  if (openLoops) *openLoops = loops.size();
  if (loops.size() < 2) return 0;
  auto pos = [&mesh](int v) -> Eigen::Vector3d { return mesh.V.row(v).transpose(); };
  std::vector<double> perimeter(loops.size(), 0);
  for (std::size_t l = 0; l < loops.size(); ++l)
    for (std::size_t i = 0; i < loops[l].size(); ++i)
      perimeter[l] += (pos(loops[l][i]) - pos(loops[l][(i + 1) % loops[l].size()])).norm();
  const std::size_t outer = std::size_t(std::max_element(perimeter.begin(), perimeter.end()) - perimeter.begin());

  // Edges of the mesh: a fill triangle must never add one of them again (an edge with three faces).
  // (A sorted vector, not a hash set: one allocation instead of one per edge.)
  std::vector<std::uint64_t> edgeList;
  edgeList.reserve(std::size_t(mesh.F.rows()) * 3);
  for (int f = 0; f < int(mesh.F.rows()); ++f)
    for (int c = 0; c < 3; ++c) edgeList.push_back(edgeKey(mesh.F(f, c), mesh.F(f, (c + 1) % 3)));
  std::sort(edgeList.begin(), edgeList.end());
  struct {
    const std::vector<std::uint64_t>& keys;
    bool count(std::uint64_t k) const { return std::binary_search(keys.begin(), keys.end(), k); }
  } meshEdges{edgeList};
  std::vector<Patch> patches;
  int nextVertex = int(mesh.V.rows());
  for (std::size_t l = 0; l < loops.size(); ++l) {
    if (l == outer) continue;
    const auto& loop = loops[l];
    Eigen::Vector3d lo = pos(loop[0]), hi = lo;
    for (int v : loop) {
      lo = lo.cwiseMin(pos(v));
      hi = hi.cwiseMax(pos(v));
    }
    if ((hi - lo).maxCoeff() > maxDiameterMm) continue;
    double diameter = 0;
    for (std::size_t i = 0; i < loop.size(); ++i)
      for (std::size_t j = i + 1; j < loop.size(); ++j)
        diameter = std::max(diameter, (pos(loop[i]) - pos(loop[j])).norm());
    if (diameter > maxDiameterMm) continue;

    Patch patch{nextVertex, {}, {}};
    auto ppos = [&](int v) -> Eigen::Vector3d { return v < patch.firstNew ? pos(v) : patch.extra[v - patch.firstNew]; };
    // Ear cutting along the loop reversed (the fill traverses each border edge opposite to the face beside it).
    std::vector<int> poly(loop.rbegin(), loop.rend());
    std::unordered_set<std::uint64_t> added;  // diagonals of this patch
    bool failed = false;
    while (poly.size() > 3 && !failed) {
      std::size_t best = poly.size();
      double bestAngle = 1e9;
      for (std::size_t i = 0; i < poly.size(); ++i) {
        const int prev = poly[(i + poly.size() - 1) % poly.size()], next = poly[(i + 1) % poly.size()];
        const std::uint64_t k = edgeKey(prev, next);
        if (meshEdges.count(k) || added.count(k)) continue;
        const double a = angleAt(ppos(prev), ppos(poly[i]), ppos(next));
        if (a < bestAngle) {
          bestAngle = a;
          best = i;
        }
      }
      if (best == poly.size()) {
        failed = true;  // every ear would duplicate an edge (a loop wrapped around a handle): left open
        break;
      }
      const int prev = poly[(best + poly.size() - 1) % poly.size()], next = poly[(best + 1) % poly.size()];
      added.insert(edgeKey(prev, next));
      patch.tris.emplace_back(prev, poly[best], next);
      poly.erase(poly.begin() + long(best));
    }
    if (failed) continue;
    if (poly.size() == 3) patch.tris.emplace_back(poly[0], poly[1], poly[2]);

    // Refinement to the border's edge length, with Delaunay flips (only edges inside the patch are flipped).
    const double edgeLen = perimeter[l] / double(loop.size());
    const double maxArea = 1.5 * std::sqrt(3.0) / 4.0 * edgeLen * edgeLen;
    for (int pass = 0; pass < 8; ++pass) {
      bool changed = false;
      const std::size_t n = patch.tris.size();
      for (std::size_t t = 0; t < n; ++t) {
        const Eigen::Vector3i tri = patch.tris[t];
        const Eigen::Vector3d a = ppos(tri[0]), b = ppos(tri[1]), c = ppos(tri[2]);
        if (0.5 * (b - a).cross(c - a).norm() <= maxArea) continue;
        const int m = patch.firstNew + int(patch.extra.size());
        patch.extra.push_back((a + b + c) / 3.0);
        patch.tris[t] = Eigen::Vector3i(tri[0], tri[1], m);
        patch.tris.emplace_back(tri[1], tri[2], m);
        patch.tris.emplace_back(tri[2], tri[0], m);
        changed = true;
      }
      for (int flipPass = 0; flipPass < 10; ++flipPass) {
        std::unordered_map<std::uint64_t, std::vector<std::pair<int, int>>> edges;  // -> (triangle, corner)
        std::unordered_set<std::uint64_t> existing;
        for (int t = 0; t < int(patch.tris.size()); ++t)
          for (int c = 0; c < 3; ++c) {
            const std::uint64_t k = edgeKey(patch.tris[t][c], patch.tris[t][(c + 1) % 3]);
            edges[k].emplace_back(t, c);
            existing.insert(k);
          }
        bool flipped = false;
        std::unordered_set<int> touched;
        for (const auto& [k, uses] : edges) {
          if (uses.size() != 2) continue;
          const auto [t1, c1] = uses[0];
          const auto [t2, c2] = uses[1];
          if (touched.count(t1) || touched.count(t2)) continue;
          const int a = patch.tris[t1][c1], b = patch.tris[t1][(c1 + 1) % 3], c = patch.tris[t1][(c1 + 2) % 3];
          const int d = patch.tris[t2][(c2 + 2) % 3];
          if (existing.count(edgeKey(c, d)) || meshEdges.count(edgeKey(c, d))) continue;
          const double opposite = angleAt(ppos(a), ppos(c), ppos(b)) + angleAt(ppos(b), ppos(d), ppos(a));
          if (opposite <= std::numbers::pi + 1e-9) continue;
          patch.tris[t1] = Eigen::Vector3i(a, d, c);
          patch.tris[t2] = Eigen::Vector3i(d, b, c);
          touched.insert(t1);
          touched.insert(t2);
          flipped = true;
        }
        if (!flipped) break;
        changed = true;
      }
      if (!changed) break;
    }
    // Fairing: the new vertices move to the mean of their neighbours; the border stays.
    if (!patch.extra.empty()) {
      std::vector<std::unordered_set<int>> nb(patch.extra.size());
      for (const auto& t : patch.tris)
        for (int c = 0; c < 3; ++c)
          for (int d = 1; d < 3; ++d) {
            const int v = t[c], w = t[(c + d) % 3];
            if (v >= patch.firstNew) nb[v - patch.firstNew].insert(w);
          }
      for (int it = 0; it < fairingIterations; ++it) {
        std::vector<Eigen::Vector3d> moved(patch.extra.size());
        for (std::size_t i = 0; i < patch.extra.size(); ++i) {
          Eigen::Vector3d s = Eigen::Vector3d::Zero();
          for (int w : nb[i]) s += ppos(w);
          moved[i] = nb[i].empty() ? patch.extra[i] : Eigen::Vector3d(s / double(nb[i].size()));
        }
        patch.extra = std::move(moved);
      }
    }
    nextVertex += int(patch.extra.size());
    patches.push_back(std::move(patch));
  }
  if (patches.empty()) return 0;

  const Eigen::Index f0 = mesh.F.rows();
  std::size_t addedFaces = 0;
  for (const auto& p : patches) addedFaces += p.tris.size();
  const bool colours = mesh.hasColors();
  const bool normals = mesh.hasNormals();
  const bool uv = mesh.hasUV();
  mesh.V.conservativeResize(nextVertex, 3);
  if (colours) mesh.C.conservativeResize(nextVertex, 3);
  mesh.F.conservativeResize(f0 + Eigen::Index(addedFaces), 3);
  if (uv) {  // hole filling precedes texturing: the filled mesh gets its texture coordinates afterwards
    mesh.TC.resize(0, 2);
    mesh.FTC.resize(0, 3);
  }
  Eigen::Index f = f0;
  for (const auto& p : patches) {
    Eigen::Vector3d meanColour = Eigen::Vector3d::Zero();
    int borderCount = 0;
    for (const auto& t : p.tris) {
      mesh.F.row(f) = t.transpose();
      ++f;
      if (colours)
        for (int c = 0; c < 3; ++c)
          if (t[c] < p.firstNew) {
            meanColour += mesh.C.row(t[c]).cast<double>().transpose();
            ++borderCount;
          }
    }
    for (std::size_t i = 0; i < p.extra.size(); ++i) {
      mesh.V.row(p.firstNew + Eigen::Index(i)) = p.extra[i].transpose();
      if (colours)
        mesh.C.row(p.firstNew + Eigen::Index(i)) =
            (meanColour / std::max(1, borderCount)).array().round().cast<std::uint8_t>().transpose();
    }
  }
  if (normals) mesh.N = vertexNormals(mesh);
  if (openLoops) *openLoops = loops.size() - patches.size();
  return patches.size();
}

void relaxTangentially(Mesh& mesh, int iterations, double lambda) {
  if (!(lambda > 0 && lambda <= 1) || iterations < 0)
    throw InvalidInputError("relaxTangentially: lambda must be in (0, 1] and iterations >= 0");
  const Eigen::Index n = mesh.V.rows();
  if (iterations == 0 || n == 0 || mesh.F.rows() == 0) return;
  // Neighbours (unique, through the faces) and the vertices on open edges (an edge of one face), which stay.
  std::vector<std::vector<int>> nb(static_cast<std::size_t>(n));
  std::unordered_map<std::uint64_t, int> edgeUse;
  edgeUse.reserve(static_cast<std::size_t>(mesh.F.rows()) * 3);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
      nb[static_cast<std::size_t>(a)].push_back(b);
      nb[static_cast<std::size_t>(b)].push_back(a);
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | static_cast<std::uint32_t>(std::max(a, b));
      ++edgeUse[key];
    }
  std::vector<char> fixed(static_cast<std::size_t>(n), 0);
  for (const auto& [key, uses] : edgeUse)
    if (uses == 1) {
      fixed[static_cast<std::size_t>(key >> 32)] = 1;
      fixed[static_cast<std::size_t>(key & 0xffffffffU)] = 1;
    }
  for (auto& list : nb) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  MatX3d next = mesh.V;
  for (int it = 0; it < iterations; ++it) {
    const MatX3d N = vertexNormals(mesh);
    for (Eigen::Index v = 0; v < n; ++v) {
      const auto& list = nb[static_cast<std::size_t>(v)];
      if (fixed[static_cast<std::size_t>(v)] || list.empty()) continue;
      Eigen::RowVector3d c = Eigen::RowVector3d::Zero();
      for (int u : list) c += mesh.V.row(u);
      c /= static_cast<double>(list.size());
      Eigen::RowVector3d d = c - mesh.V.row(v);
      const Eigen::RowVector3d nv = N.row(v);
      if (nv.squaredNorm() > 0) d -= d.dot(nv) * nv;
      next.row(v) = mesh.V.row(v) + lambda * d;
    }
    mesh.V = next;
  }
  if (mesh.N.rows() == n) mesh.N = vertexNormals(mesh);
}

namespace {

// The faces around each vertex, as compressed rows: faces(v) lists the rows of mesh.F that use vertex v.
class FaceStar {
 public:
  explicit FaceStar(const Mesh& mesh) : start_(static_cast<std::size_t>(mesh.V.rows()) + 1, 0) {
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) ++start_[static_cast<std::size_t>(mesh.F(f, k)) + 1];
    std::partial_sum(start_.begin(), start_.end(), start_.begin());
    faces_.resize(static_cast<std::size_t>(start_.back()));
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
      for (int k = 0; k < 3; ++k)
        faces_[static_cast<std::size_t>(fill[static_cast<std::size_t>(mesh.F(f, k))]++)] = int(f);
  }
  std::span<const int> faces(int v) const {
    const auto b = static_cast<std::size_t>(start_[static_cast<std::size_t>(v)]);
    const auto e = static_cast<std::size_t>(start_[static_cast<std::size_t>(v) + 1]);
    return {faces_.data() + b, e - b};
  }

 private:
  std::vector<int> start_, faces_;
};

// The boundary loop with the longest perimeter (boundaryLoops' walk, on the half-edges that no other face shares),
// empty when the mesh has none.
std::vector<int> longestBoundaryLoop(const Mesh& mesh, const FaceStar& star) {
  std::unordered_multimap<int, int> next;  // boundary half-edge a -> b as its face traverses it
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
      bool shared = false;
      for (int g : star.faces(a))
        if (g != f && (mesh.F(g, 0) == b || mesh.F(g, 1) == b || mesh.F(g, 2) == b)) shared = true;
      if (!shared) next.emplace(a, b);
    }
  std::vector<int> best;
  double bestPerimeter = -1;
  for (std::vector<int>& loop : walkBoundary(std::move(next))) {
    double perimeter = 0;
    for (std::size_t i = 0; i < loop.size(); ++i)
      perimeter += (mesh.V.row(loop[i]) - mesh.V.row(loop[(i + 1) % loop.size()])).norm();
    if (perimeter > bestPerimeter) {
      bestPerimeter = perimeter;
      best = std::move(loop);
    }
  }
  return best;
}

}  // namespace

void smoothOuterBorder(Mesh& mesh, int iterations, double lambda, double mu, int carryRings) {
  if (!(lambda > 0 && lambda < 1) || !(mu > -1 && mu < -lambda) || iterations < 0 || carryRings < 0)
    throw InvalidInputError(
        "smoothOuterBorder: lambda must be in (0, 1), mu in (-1, -lambda), iterations and carryRings >= 0");
  const Eigen::Index nv = mesh.V.rows();
  if (iterations == 0 || mesh.F.rows() == 0) return;
  // The border's edges and the rings inside it are read off the faces around each vertex: on a 95k-vertex scan the
  // border is found in a quarter of the time of boundaryLoops' sorted half-edges (the landmark stage runs this on
  // every scan).
  const FaceStar star(mesh);
  const std::vector<int> loop = longestBoundaryLoop(mesh, star);
  const std::size_t n = loop.size();
  if (n < 4) return;
  // A vertex the loop passes twice (where two stretches of the border touch) stays where it is.
  std::unordered_map<int, int> passes;
  for (int v : loop) ++passes[v];
  std::vector<char> pinned(n);
  for (std::size_t i = 0; i < n; ++i) pinned[i] = passes[loop[i]] > 1;

  // 1. The border's new course: λ|μ steps on a copy of its positions.
  std::vector<Eigen::RowVector3d> cur(n), next(n);
  for (std::size_t i = 0; i < n; ++i) cur[i] = mesh.V.row(loop[i]);
  for (int it = 0; it < iterations; ++it)
    for (const double f : {lambda, mu}) {
      for (std::size_t i = 0; i < n; ++i)
        next[i] = pinned[i] ? cur[i] : cur[i] + f * (0.5 * (cur[(i + n - 1) % n] + cur[(i + 1) % n]) - cur[i]);
      std::swap(cur, next);
    }

  // 2. The displacement, carried into the strip inside the border: ring r (edges from the border) takes the mean of
  // its ring r-1 neighbours' displacement times (K+1-r)/(K+2-r), so it falls off linearly to nothing at ring K+1
  // and the triangles along the border move with it instead of being squeezed.
  MatX3d disp = MatX3d::Zero(nv, 3);
  std::vector<int> ring(static_cast<std::size_t>(nv), -1);
  for (std::size_t i = 0; i < n; ++i) {
    disp.row(loop[i]) = cur[i] - mesh.V.row(loop[i]);
    ring[static_cast<std::size_t>(loop[i])] = 0;
  }
  auto ringOf = [&ring](int v) -> int& { return ring[static_cast<std::size_t>(v)]; };
  std::vector<int> front(loop.begin(), loop.end());
  for (int r = 1; r <= carryRings && !front.empty(); ++r) {
    std::vector<int> inner;
    for (int v : front)
      for (int f : star.faces(v))
        for (int k = 0; k < 3; ++k)
          if (const int u = mesh.F(f, k); ringOf(u) < 0) {
            ringOf(u) = r;
            inner.push_back(u);
          }
    const double keep = double(carryRings + 1 - r) / double(carryRings + 2 - r);
    for (int u : inner) {
      // The mean over u's neighbours in ring r-1 (each counted once, though two of u's faces share it).
      Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
      std::vector<int> seen;
      for (int f : star.faces(u))
        for (int k = 0; k < 3; ++k)
          if (const int w = mesh.F(f, k); ringOf(w) == r - 1 && std::find(seen.begin(), seen.end(), w) == seen.end()) {
            seen.push_back(w);
            sum += disp.row(w);
          }
      if (!seen.empty()) disp.row(u) = keep * sum / double(seen.size());
    }
    front = std::move(inner);
  }

  // 3. No triangle may turn over or collapse: where a face's normal would turn by more than 60° or its area halve (the
  // two sides of a notch in the border pulled together), its vertices' displacements are halved (up to 8 times; then
  // dropped).
  const MatX3d V0 = mesh.V;
  auto faceNormal = [](const MatX3d& V, const Eigen::Vector3i& f) -> Eigen::Vector3d {
    const Eigen::Vector3d a = V.row(f(0)), b = V.row(f(1)), c = V.row(f(2));
    return (b - a).cross(c - a);
  };
  std::vector<Eigen::Index> touched;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (ringOf(mesh.F(f, k)) >= 0) {
        touched.push_back(f);
        break;
      }
  for (int attempt = 0; attempt <= 8; ++attempt) {
    for (Eigen::Index f : touched)
      for (int k = 0; k < 3; ++k) mesh.V.row(mesh.F(f, k)) = V0.row(mesh.F(f, k)) + disp.row(mesh.F(f, k));
    std::vector<int> bad;
    for (Eigen::Index f : touched) {
      const Eigen::Vector3i face = mesh.F.row(f);
      const Eigen::Vector3d before = faceNormal(V0, face), after = faceNormal(mesh.V, face);
      if (after.dot(before) < 0.5 * after.norm() * before.norm() || after.norm() < 0.5 * before.norm())
        for (int k = 0; k < 3; ++k) bad.push_back(face(k));
    }
    if (bad.empty()) break;
    for (int v : bad) disp.row(v) *= attempt < 8 ? 0.5 : 0.0;
    if (attempt == 8)
      for (int v : bad) mesh.V.row(v) = V0.row(v) + disp.row(v);
  }
  if (mesh.N.rows() == nv) mesh.N = vertexNormals(mesh);
}

}  // namespace facebooth::fusion
