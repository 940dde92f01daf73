// Marching-cubes case table (private): built once from the cube's faces instead of typed in.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

namespace facebooth::fusion::detail {

// Corner c of a cell is at offset (c & 1, (c >> 1) & 1, (c >> 2) & 1) in nodes.
// Edge e joins corners kEdgeCorners[e][0] -> [1] along axis kEdgeAxis[e]; [0] is the lower corner.
extern const std::array<std::array<int, 2>, 12> kEdgeCorners;
extern const std::array<int, 12> kEdgeAxis;

// For case index m (bit c set = corner c negative), the triangles as edge triples, counter-clockwise seen from the
// positive side.
struct McTable {
  std::array<std::vector<std::array<std::uint8_t, 3>>, 256> triangles;
};
const McTable& mcTable();

}  // namespace facebooth::fusion::detail
