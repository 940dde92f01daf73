// Region selection (appliance/regions) on the ICT FaceKit head: every part available, its invariants, scaling,
// mirroring, bad landmarks; the preset.
#include "facebooth/regions/regions.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/landmarks/points.hpp"
#include "facebooth/test_support/face_fixture.hpp"

#include <gtest/gtest.h>

#include <iostream>

using namespace facebooth;
using regions::Region;

TEST(RegionsIct, EveryPartIsAvailable) {
  const auto f = test_support::ictFace();
  const auto& preset = regions::defaultPreset();
  const auto ctx = regions::makeFaceContext(f.mesh, f.landmarks, preset);
  EXPECT_NEAR(ctx.scale, ctx.iodMm / 63.0, 1e-12);
  for (const auto& part : regions::partNames()) {
    SCOPED_TRACE(part);
    const Region r = regions::selectRegion(part, ctx, preset);
    EXPECT_TRUE(r.available()) << r.unavailable;
    EXPECT_FALSE(r.cores.empty());
    for (const auto& [name, core] : r.cores) EXPECT_FALSE(core.empty()) << name;
    EXPECT_FALSE(r.transition.empty());
    std::cout << part;
    for (const auto& [name, core] : r.cores) std::cout << " core[" << name << "]=" << core.size();
    std::cout << " transition=" << r.transition.size() << "\n";
  }
}
