#include "facebooth/test_support/subdivide.hpp"

#include <algorithm>
#include <map>
#include <utility>
#include <vector>

namespace facebooth::test_support {

Mesh subdivideMidpoint(const Mesh& in) {
  Mesh out;
  std::map<std::pair<int, int>, int> mid;
  std::vector<Eigen::RowVector3d> V;
  V.reserve(static_cast<std::size_t>(in.V.rows() + in.F.rows() * 3 / 2 + 16));
  for (Eigen::Index v = 0; v < in.V.rows(); ++v) V.emplace_back(in.V.row(v));
  const auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto [it, inserted] = mid.try_emplace(key, static_cast<int>(V.size()));
    if (inserted) V.push_back(0.5 * (in.V.row(a) + in.V.row(b)));
    return it->second;
  };
  out.F.resize(4 * in.F.rows(), 3);
  for (Eigen::Index f = 0; f < in.F.rows(); ++f) {
    const int a = in.F(f, 0), b = in.F(f, 1), c = in.F(f, 2);
    const int ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
    out.F.row(4 * f) << a, ab, ca;
    out.F.row(4 * f + 1) << b, bc, ab;
    out.F.row(4 * f + 2) << c, ca, bc;
    out.F.row(4 * f + 3) << ab, bc, ca;
  }
  out.V.resize(static_cast<Eigen::Index>(V.size()), 3);
  for (std::size_t i = 0; i < V.size(); ++i) out.V.row(static_cast<Eigen::Index>(i)) = V[i];
  return out;
}

}  // namespace facebooth::test_support
