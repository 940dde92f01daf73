// fuseSurface: points -> sparse signed distance grid (hashed 8³ blocks) -> marching cubes -> cleanup.
#include "facebooth/fusion/surface.hpp"

#include "mc_table.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/core/log.hpp"
#include "facebooth/fusion/mesh_cleanup.hpp"

#include <opencv2/core.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <unordered_map>

namespace facebooth::fusion {
namespace {

constexpr int kB = 8;  // nodes per block side
constexpr int kBlockNodes = kB * kB * kB;
constexpr std::int64_t kKeyOffset = 1 << 20;

// Voxel sizes (mm): finer than the booth's point spacing (~0.2 mm) makes no surface and ~10⁵ blocks of memory.
constexpr double kMinVoxelMm = 0.2, kMaxVoxelMm = 20.0;

std::uint64_t packKey(std::int64_t x, std::int64_t y, std::int64_t z) {
  return (std::uint64_t(x + kKeyOffset) << 42) | (std::uint64_t(y + kKeyOffset) << 21) | std::uint64_t(z + kKeyOffset);
}

// Per node: the points whose nearest node it is, as sums that make the kernel sum exact per point plane:
// Σ w n·(x - p) = N·(x - x_node) - D.
struct Moments {
  float w = 0;                                  // Σ w
  Eigen::Vector3f s = Eigen::Vector3f::Zero();  // Σ w (p - x_node)
  Eigen::Vector3f n = Eigen::Vector3f::Zero();  // Σ w n
  float d = 0;                                  // Σ w n·(p - x_node)
};

struct Block {
  Eigen::Vector3i coord;             // block coordinates (node = kB·coord + local)
  int moments = -1;                  // index into the moments pool, -1 = no points in this block
  std::array<int, 27> neighbours{};  // block index of coord + (dx, dy, dz), -1 = none; [13] = itself
  std::vector<float> f;              // signed distance per node (mm), NaN = no data
  std::vector<int> edgeVertex;       // 3 per node: vertex on the edge to the +x/+y/+z neighbour, -1 = none
  std::vector<std::uint8_t> active;  // per node: some node within one node of it carries points
};

int neighbourSlot(int dx, int dy, int dz) { return (dx + 1) + 3 * (dy + 1) + 9 * (dz + 1); }

class SparseVolume {
 public:
  explicit SparseVolume(double h) : h_(h) {}

  int blockAt(const Eigen::Vector3i& c, bool create) {
    const std::uint64_t key = packKey(c.x(), c.y(), c.z());
    auto it = index_.find(key);
    if (it != index_.end()) return it->second;
    if (!create) return -1;
    const int b = int(blocks_.size());
    index_.emplace(key, b);
    Block blk;
    blk.coord = c;
    blocks_.push_back(std::move(blk));
    return b;
  }

  // Adds one point (rig frame, mm) with unit normal n and weight w.
  void add(const Eigen::Vector3f& p, const Eigen::Vector3f& n, float w) {
    const Eigen::Vector3i node((p.cast<double>() / h_).array().round().cast<int>());
    const Eigen::Vector3i bc(floorDiv(node.x()), floorDiv(node.y()), floorDiv(node.z()));
    if (bc != lastCoord_ || lastBlock_ < 0) {
      lastBlock_ = blockAt(bc, true);
      lastCoord_ = bc;
      if (blocks_[lastBlock_].moments < 0) {
        blocks_[lastBlock_].moments = int(pool_.size());
        pool_.push_back(std::make_unique<Moments[]>(kBlockNodes));  // one allocation per block: no regrowth copies
      }
    }
    const Eigen::Vector3i l = node - kB * bc;
    Moments& m = pool_[std::size_t(blocks_[lastBlock_].moments)][local(l)];
    const Eigen::Vector3f rel = p - (node.cast<double>() * h_).cast<float>();
    m.w += w;
    m.s += w * rel;
    m.n += w * n;
    m.d += w * n.dot(rel);
  }

  // Blocks next to point-carrying nodes at a block face also get distances (else cells across the face are lost).
  void addBorderBlocks() {
    const std::size_t n = blocks_.size();
    for (std::size_t b = 0; b < n; ++b) {
      if (blocks_[b].moments < 0) continue;
      std::array<bool, 6> face{};  // -x +x -y +y -z +z
      const Moments* m = pool_[std::size_t(blocks_[b].moments)].get();
      for (int z = 0; z < kB; ++z)
        for (int y = 0; y < kB; ++y)
          for (int x = 0; x < kB; ++x) {
            if (m[local({x, y, z})].w <= 0) continue;
            face[0] |= x == 0;
            face[1] |= x == kB - 1;
            face[2] |= y == 0;
            face[3] |= y == kB - 1;
            face[4] |= z == 0;
            face[5] |= z == kB - 1;
          }
      const Eigen::Vector3i c = blocks_[b].coord;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            if ((dx == -1 && !face[0]) || (dx == 1 && !face[1]) || (dy == -1 && !face[2]) || (dy == 1 && !face[3]) ||
                (dz == -1 && !face[4]) || (dz == 1 && !face[5]) || (dx == 0 && dy == 0 && dz == 0))
              continue;
            blockAt(c + Eigen::Vector3i(dx, dy, dz), true);
          }
    }
    for (auto& blk : blocks_) {
      blk.active.assign(kBlockNodes, 0);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx)
            blk.neighbours[neighbourSlot(dx, dy, dz)] = blockAt(blk.coord + Eigen::Vector3i(dx, dy, dz), false);
    }
    // Nodes within one node of a point-carrying node are the only ones that can get a distance: marked once here
    // (scatter from the few occupied nodes) instead of every node of every block gathering its 27 neighbours.
    for (auto& blk : blocks_) {
      if (blk.moments < 0) continue;
      const Moments* m = pool_[std::size_t(blk.moments)].get();
      for (int z = 0; z < kB; ++z)
        for (int y = 0; y < kB; ++y)
          for (int x = 0; x < kB; ++x) {
            if (m[local({x, y, z})].w <= 0) continue;
            for (int dz = -1; dz <= 1; ++dz)
              for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                  int xx = x + dx, yy = y + dy, zz = z + dz;
                  Block* b = const_cast<Block*>(resolve(blk, xx, yy, zz));
                  if (b) b->active[std::size_t(local({xx, yy, zz}))] = 1;
                }
          }
    }
  }

  // The implicit surface at every node: f(x) = Σ k(x) w n·(x - p) / Σ k(x) w over the points of the 27 nearest
  // nodes, k = Gaussian of |x - centroid of the node's points|. Returns the number of nodes with a value.
  std::size_t evaluate(double sigmaMm, double minWeight, double truncationMm) {
    const float inv2s2 = float(1.0 / (2.0 * sigmaMm * sigmaMm));
    const float hf = float(h_);
    std::vector<std::size_t> counts(blocks_.size(), 0);
    cv::parallel_for_(cv::Range(0, int(blocks_.size())), [&](const cv::Range& range) {
      for (int b = range.start; b < range.end; ++b) {
        Block& blk = blocks_[std::size_t(b)];
        blk.f.assign(kBlockNodes, std::numeric_limits<float>::quiet_NaN());
        for (int z = 0; z < kB; ++z)
          for (int y = 0; y < kB; ++y)
            for (int x = 0; x < kB; ++x) {
              if (!blk.active[std::size_t(local({x, y, z}))]) continue;
              double num = 0, den = 0, raw = 0;
              for (int dz = -1; dz <= 1; ++dz)
                for (int dy = -1; dy <= 1; ++dy)
                  for (int dx = -1; dx <= 1; ++dx) {
                    const Moments* m = momentsAt(blk, x + dx, y + dy, z + dz);
                    if (!m || m->w <= 0) continue;
                    // Offset of the neighbour node from this node, and of its points' centroid.
                    const Eigen::Vector3f off(float(dx) * hf, float(dy) * hf, float(dz) * hf);
                    const Eigen::Vector3f c = off + m->s / m->w;
                    const float k = std::exp(-c.squaredNorm() * inv2s2);
                    num += double(k) * double(-m->n.dot(off) - m->d);
                    den += double(k) * double(m->w);
                    raw += double(m->w);
                  }
              // Validity from the plain weight of the points around (the kernel sum falls off with the node's
              // distance from the surface, and nodes a voxel off the surface are needed on both sides of it).
              if (raw < minWeight || den < 1e-6) continue;
              const double f = num / den;
              if (std::abs(f) > truncationMm) continue;
              blk.f[std::size_t(local({x, y, z}))] = float(f);
              ++counts[std::size_t(b)];
            }
      }
    });
    std::size_t total = 0;
    for (auto c : counts) total += c;
    return total;
  }

  // snap: SurfaceParams::snapFraction; *snapped: the vertices merged away.
  Mesh extract(double snap, std::size_t* snapped) {
    const auto& table = detail::mcTable();
    std::vector<std::vector<Eigen::Vector3d>> verts(blocks_.size());
    std::vector<std::vector<std::int64_t>> nodeKeys(blocks_.size());  // the grid node a vertex snaps to, -1 = none
    cv::parallel_for_(cv::Range(0, int(blocks_.size())), [&](const cv::Range& range) {
      for (int b = range.start; b < range.end; ++b) {
        Block& blk = blocks_[std::size_t(b)];
        blk.edgeVertex.assign(3 * kBlockNodes, -1);
        for (int z = 0; z < kB; ++z)
          for (int y = 0; y < kB; ++y)
            for (int x = 0; x < kB; ++x) {
              const float v0 = blk.f[std::size_t(local({x, y, z}))];
              if (std::isnan(v0)) continue;
              for (int a = 0; a < 3; ++a) {
                const float v1 = valueAt(blk, x + (a == 0), y + (a == 1), z + (a == 2));
                if (std::isnan(v1) || (v0 < 0) == (v1 < 0)) continue;
                const double t = double(v0) / (double(v0) - double(v1));
                Eigen::Vector3d g = (kB * blk.coord + Eigen::Vector3i(x, y, z)).cast<double>();
                g[a] += t;
                blk.edgeVertex[std::size_t(3 * local({x, y, z}) + a)] = int(verts[std::size_t(b)].size());
                verts[std::size_t(b)].push_back(h_ * g);
                std::int64_t key = -1;
                if (t < snap || t > 1.0 - snap) {
                  Eigen::Vector3i n = kB * blk.coord + Eigen::Vector3i(x, y, z);
                  if (t > 1.0 - snap) n[a] += 1;
                  key = (std::int64_t(n.x() + (1 << 20)) << 42) | (std::int64_t(n.y() + (1 << 20)) << 21) |
                        std::int64_t(n.z() + (1 << 20));
                }
                nodeKeys[std::size_t(b)].push_back(key);
              }
            }
      }
    });
    std::vector<int> offset(blocks_.size() + 1, 0);
    for (std::size_t b = 0; b < blocks_.size(); ++b) offset[b + 1] = offset[b] + int(verts[b].size());
    std::vector<std::vector<Eigen::Vector3i>> faces(blocks_.size());
    cv::parallel_for_(cv::Range(0, int(blocks_.size())), [&](const cv::Range& range) {
      for (int b = range.start; b < range.end; ++b) {
        const Block& blk = blocks_[std::size_t(b)];
        for (int z = 0; z < kB; ++z)
          for (int y = 0; y < kB; ++y)
            for (int x = 0; x < kB; ++x) {
              int m = 0;
              bool ok = true;
              for (int c = 0; c < 8 && ok; ++c) {
                const float v = valueAt(blk, x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1));
                ok = !std::isnan(v);
                if (v < 0) m |= 1 << c;
              }
              if (!ok || m == 0 || m == 255) continue;
              for (const auto& tri : table.triangles[std::size_t(m)]) {
                Eigen::Vector3i f;
                for (int t = 0; t < 3; ++t) {
                  const int c = detail::kEdgeCorners[tri[t]][0];
                  f[t] = edgeVertexAt(blk, x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1),
                                      detail::kEdgeAxis[tri[t]], offset);
                }
                faces[std::size_t(b)].push_back(f);
              }
            }
      }
    });
    // Snapping: every vertex near a grid node becomes that node's one vertex (the mean of its vertices); the others
    // keep their own. Block order, then vertex order: the result does not depend on the threads.
    std::vector<int> remap(std::size_t(offset.back()));
    std::vector<Eigen::Vector3d> out;
    std::vector<int> count;
    out.reserve(std::size_t(offset.back()));
    std::unordered_map<std::int64_t, int> nodeVertex;
    nodeVertex.reserve(std::size_t(offset.back()) / 4);
    for (std::size_t b = 0; b < blocks_.size(); ++b)
      for (std::size_t i = 0; i < verts[b].size(); ++i) {
        const std::int64_t key = nodeKeys[b][i];
        int& r = remap[std::size_t(offset[b]) + i];
        if (key >= 0) {
          const auto [it, added] = nodeVertex.emplace(key, int(out.size()));
          if (!added) {
            r = it->second;
            out[std::size_t(r)] += verts[b][i];
            ++count[std::size_t(r)];
            continue;
          }
        }
        r = int(out.size());
        out.push_back(verts[b][i]);
        count.push_back(1);
      }
    if (snapped) *snapped = std::size_t(offset.back()) - out.size();
    Mesh mesh;
    mesh.V.resize(Eigen::Index(out.size()), 3);
    for (std::size_t i = 0; i < out.size(); ++i) mesh.V.row(Eigen::Index(i)) = (out[i] / count[i]).transpose();
    // Faces: remapped; a face with a repeated corner collapsed and is dropped, and so are both faces of a pair on the
    // same three vertices (two faces folded onto each other where a cell's triangles collapsed).
    std::vector<Eigen::Vector3i> kept;
    struct TripleHash {
      std::size_t operator()(const std::array<int, 3>& c) const {
        std::uint64_t h = std::uint64_t(c[0]) * 0x9E3779B97F4A7C15ull;
        h ^= std::uint64_t(c[1]) + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2);
        h ^= std::uint64_t(c[2]) + 0x94D049BB133111EBull + (h << 6) + (h >> 2);
        return std::size_t(h);
      }
    };
    std::unordered_map<std::array<int, 3>, int, TripleHash> seen;  // sorted corners -> index in kept, -1 = a pair
    std::size_t faceCount = 0;
    for (const auto& fb : faces) faceCount += fb.size();
    seen.reserve(faceCount);
    kept.reserve(faceCount);
    for (const auto& fb : faces)
      for (const auto& f0 : fb) {
        const Eigen::Vector3i f(remap[std::size_t(f0[0])], remap[std::size_t(f0[1])], remap[std::size_t(f0[2])]);
        if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) continue;
        std::array<int, 3> c{f[0], f[1], f[2]};
        std::sort(c.begin(), c.end());
        const auto [it, added] = seen.emplace(c, int(kept.size()));
        if (!added) {
          if (it->second >= 0) kept[std::size_t(it->second)] = Eigen::Vector3i(-1, -1, -1);
          it->second = -1;
          continue;
        }
        kept.push_back(f);
      }
    // Snapping can put a third face on an edge (two cells' triangles meeting at a snapped node): the faces of such
    // an edge are dropped (a hole of a few 0.1 mm² the hole filling closes), so the mesh stays edge-manifold for the
    // cleanup that follows.
    if (snap > 0) {
      std::unordered_map<std::uint64_t, int> edgeFaces;
      edgeFaces.reserve(kept.size() * 3 / 2 + 1);
      const auto edgeKey = [](int a, int b) {
        return (std::uint64_t(std::min(a, b)) << 32) | std::uint64_t(std::uint32_t(std::max(a, b)));
      };
      for (const auto& f : kept)
        if (f[0] >= 0)
          for (int c = 0; c < 3; ++c) ++edgeFaces[edgeKey(f[c], f[(c + 1) % 3])];
      for (auto& f : kept)
        if (f[0] >= 0)
          for (int c = 0; c < 3; ++c)
            if (edgeFaces[edgeKey(f[c], f[(c + 1) % 3])] > 2) {
              f = Eigen::Vector3i(-1, -1, -1);
              break;
            }
    }
    std::size_t nf = 0;
    for (const auto& f : kept) nf += f[0] >= 0;
    mesh.F.resize(Eigen::Index(nf), 3);
    Eigen::Index k = 0;
    for (const auto& f : kept)
      if (f[0] >= 0) mesh.F.row(k++) = f.transpose();
    // Vertices no face uses any more (every face of a snapped node collapsed) are removed.
    std::vector<int> used(out.size(), -1);
    int n = 0;
    for (Eigen::Index r = 0; r < mesh.F.rows(); ++r)
      for (int c = 0; c < 3; ++c) {
        int& u = used[std::size_t(mesh.F(r, c))];
        if (u < 0) u = n++;
        mesh.F(r, c) = u;
      }
    MatX3d V(n, 3);
    for (std::size_t i = 0; i < out.size(); ++i)
      if (used[i] >= 0) V.row(used[i]) = mesh.V.row(Eigen::Index(i));
    mesh.V = std::move(V);
    return mesh;
  }

  std::size_t blockCount() const { return blocks_.size(); }

 private:
  static int floorDiv(int a) { return a >= 0 ? a / kB : -((-a + kB - 1) / kB); }
  static int local(const Eigen::Vector3i& l) { return l.x() + kB * (l.y() + kB * l.z()); }

  // The block holding local coordinates (x, y, z) of blk (each in -1..kB), and the coordinates inside it.
  const Block* resolve(const Block& blk, int& x, int& y, int& z) const {
    const int bx = x < 0 ? -1 : x >= kB ? 1 : 0, by = y < 0 ? -1 : y >= kB ? 1 : 0, bz = z < 0 ? -1 : z >= kB ? 1 : 0;
    const int nb = blk.neighbours[neighbourSlot(bx, by, bz)];
    if (nb < 0) return nullptr;
    x -= bx * kB;
    y -= by * kB;
    z -= bz * kB;
    return &blocks_[std::size_t(nb)];
  }
  const Moments* momentsAt(const Block& blk, int x, int y, int z) const {
    const Block* b = resolve(blk, x, y, z);
    if (!b || b->moments < 0) return nullptr;
    return &pool_[std::size_t(b->moments)][std::size_t(local({x, y, z}))];
  }
  float valueAt(const Block& blk, int x, int y, int z) const {
    const Block* b = resolve(blk, x, y, z);
    return b ? b->f[std::size_t(local({x, y, z}))] : std::numeric_limits<float>::quiet_NaN();
  }
  int edgeVertexAt(const Block& blk, int x, int y, int z, int axis, const std::vector<int>& offset) const {
    const Block* b = resolve(blk, x, y, z);
    const int v = b->edgeVertex[std::size_t(3 * local({x, y, z}) + axis)];
    return offset[std::size_t(b - blocks_.data())] + v;
  }

  double h_;
  std::unordered_map<std::uint64_t, int> index_;
  std::vector<Block> blocks_;
  std::vector<std::unique_ptr<Moments[]>> pool_;
  Eigen::Vector3i lastCoord_ = Eigen::Vector3i::Zero();
  int lastBlock_ = -1;
};

// Finite and within ±100 m of the rig (the grid's integer keys hold ±2^20 nodes): anything else is not a point of
// the booth and is ignored rather than overflowing the keys.
bool inRange(const Eigen::Vector3f& p) { return p.allFinite() && p.cwiseAbs().maxCoeff() < 1e5f; }

double msSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Voxel size for about `target` marching-cubes vertices: a surface of area A crossed by a grid of spacing h has
// ≈ A·(|nx|+|ny|+|nz|)/h² sign-changing edges, and about as many occupied cells; so the occupied cells at a
// coarse spacing h0 give A·(|nx|+|ny|+|nz|) ≈ cells·h0², and h = h0·sqrt(cells / target).
double voxelFor(std::span<const sl::PointCloud> clouds, double minConfidence, std::size_t target) {
  // h0 and the grid's offset are odd values so that a plane at round coordinates (a test's z = 500) does not lie on
  // cell faces, where its noise would fill two layers of cells.
  constexpr double h0 = 2.137, shift = 0.371;
  // Cells count when they hold enough points (sparse strays, the noise spilling into the next cell layer and the
  // thin rim of grazing views make no surface of their own).
  constexpr int kStride = 3, kMinPoints = 8;
  std::vector<std::uint64_t> keys;  // sorted and counted in runs: cheaper than a hash map of ~10⁵ cells
  for (const auto& c : clouds)
    for (std::size_t i = 0; i < c.size(); i += kStride) {
      if (c.confidence[i] < minConfidence || !inRange(c.points[i])) continue;
      const Eigen::Vector3i g((c.points[i].cast<double>() / h0).array().operator+(shift).floor().cast<int>());
      keys.push_back(packKey(g.x(), g.y(), g.z()));
    }
  std::sort(keys.begin(), keys.end());
  std::size_t occupied = 0;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    occupied += j - i >= std::size_t(kMinPoints);
    i = j;
  }
  // The cells' count ≈ the crossings' count for an ideal surface; on the booth's scans the result spreads over
  // 0.8-1.25x the target (see README: how much of the occupied area survives cleanup differs by head).
  return h0 * std::sqrt(double(occupied) / double(target));
}

}  // namespace

Mesh fuseSurface(std::span<const sl::PointCloud> clouds, std::span<const Eigen::Vector3d> cameraCentres,
                 const SurfaceParams& params, SurfaceReport* report) {
  if (clouds.empty()) throw InvalidInputError("fuseSurface: no point clouds");
  if (clouds.size() != cameraCentres.size())
    throw InvalidInputError("fuseSurface: " + std::to_string(clouds.size()) + " clouds but " +
                            std::to_string(cameraCentres.size()) + " camera centres");
  std::size_t usable = 0;
  for (std::size_t c = 0; c < clouds.size(); ++c) {
    const auto& pc = clouds[c];
    if (pc.normals.size() != pc.points.size() || pc.confidence.size() != pc.points.size())
      throw InvalidInputError("fuseSurface: cloud " + std::to_string(c) + " has " + std::to_string(pc.points.size()) +
                              " points, " + std::to_string(pc.normals.size()) + " normals and " +
                              std::to_string(pc.confidence.size()) + " confidences");
    if (!cameraCentres[c].allFinite())
      throw InvalidInputError("fuseSurface: camera centre " + std::to_string(c) + " is not finite");
    usable += pc.size();
  }
  if (usable == 0) throw InvalidInputError("fuseSurface: every cloud is empty");
  if (params.voxelMm < 0 || (params.voxelMm > 0 && params.voxelMm < kMinVoxelMm) ||
      (params.voxelMm == 0 && params.targetVertices < 100) || params.truncationMm < 0 ||
      !(params.kernelSigmaVoxels > 0) || params.minNodeWeight < 0 || params.maxHoleDiameterMm < 0 ||
      params.minComponentFraction < 0 || params.minComponentFraction > 1 || params.fairingIterations < 0 ||
      !(params.snapFraction >= 0 && params.snapFraction < 0.5) || params.relaxIterations < 0)
    throw InvalidInputError(
        "fuseSurface: a parameter is out of range (voxelMm 0 or ≥ 0.2, targetVertices ≥ 100 when "
        "voxelMm = 0, truncationMm ≥ 0, kernelSigmaVoxels > 0, minComponentFraction in [0, 1], snapFraction in "
        "[0, 0.5))");
  auto log = logger("recon");
  SurfaceReport rep;
  auto t0 = std::chrono::steady_clock::now();
  double h = params.voxelMm;
  if (h == 0) {
    h = voxelFor(clouds, params.minConfidence, params.targetVertices);
    if (!(h > 0)) throw InvalidInputError("fuseSurface: no usable point (no cell holds enough points)");
    h = std::clamp(h, kMinVoxelMm, kMaxVoxelMm);
  }
  rep.voxelMm = h;

  SparseVolume vol(h);
  for (std::size_t c = 0; c < clouds.size(); ++c) {
    const auto& pc = clouds[c];
    const Eigen::Vector3f centre = cameraCentres[c].cast<float>();
    for (std::size_t i = 0; i < pc.size(); ++i) {
      const float conf = pc.confidence[i];
      if (!(conf >= params.minConfidence) || !inRange(pc.points[i]) || !pc.normals[i].allFinite()) continue;
      Eigen::Vector3f n = pc.normals[i];
      const float len = n.norm();
      if (len < 0.5f) continue;
      n /= len;
      const Eigen::Vector3f view = (centre - pc.points[i]).normalized();
      float cosView = n.dot(view);
      if (cosView < 0) {  // a normal facing away from its camera: flipped (the camera saw this side)
        n = -n;
        cosView = -cosView;
      }
      const float w = conf * (params.viewAnglePower > 0 ? std::pow(cosView, float(params.viewAnglePower)) : 1.0f);
      if (w <= 0) continue;
      vol.add(pc.points[i], n, w);
      ++rep.points;
    }
  }
  if (rep.points == 0) throw InvalidInputError("fuseSurface: no point passes the confidence/normal checks");
  vol.addBorderBlocks();
  const double truncation = params.truncationMm > 0 ? params.truncationMm : 2.0 * h;
  rep.voxels = vol.evaluate(params.kernelSigmaVoxels * h, params.minNodeWeight, truncation);
  rep.blocks = vol.blockCount();
  rep.integrateMs = msSince(t0);

  t0 = std::chrono::steady_clock::now();
  Mesh mesh = vol.extract(params.snapFraction, &rep.snappedVertices);
  rep.extractMs = msSince(t0);
  if (mesh.F.rows() == 0) throw InvalidInputError("fuseSurface: the points give no surface (too few or too sparse)");

  t0 = std::chrono::steady_clock::now();
  rep.removedComponents = keepLargestComponents(mesh, params.minComponentFraction);
  rep.splitVertices = splitNonManifoldVertices(mesh);
  // Splitting a bow-tie vertex can cut a sliver (often a single triangle) off the surface: drop such pieces too, or
  // the hole filling would close each one with a back-to-back copy of itself (a duplicate face).
  if (rep.splitVertices > 0) rep.removedComponents += keepLargestComponents(mesh, params.minComponentFraction);
  rep.filledHoles = fillHoles(mesh, params.maxHoleDiameterMm, params.fairingIterations, &rep.openBoundaries);
  relaxTangentially(mesh, params.relaxIterations);
  mesh.N = vertexNormals(mesh);
  rep.cleanupMs = msSince(t0);
  log->debug(
      "fuseSurface: voxel {:.3f} mm, {} points, {} blocks, {} nodes, {} vertices ({} snapped), {} faces, {} "
      "components dropped, {} holes filled, {} open loops; {:.0f} / {:.0f} / {:.0f} ms",
      h, rep.points, rep.blocks, rep.voxels, mesh.V.rows(), rep.snappedVertices, mesh.F.rows(), rep.removedComponents,
      rep.filledHoles,
      rep.openBoundaries, rep.integrateMs, rep.extractMs, rep.cleanupMs);
  if (report) *report = rep;
  return mesh;
}

}  // namespace facebooth::fusion
