// Region selection (appliance/regions) on the ICT FaceKit head (tests/support): every part available, its
// invariants (disjoint, connected, the transition surrounding the core), cores near their landmarks, scaling,
// mirroring, bad landmarks, geometry sliders; the preset; the fixture itself.
#include "facebooth/regions/regions.hpp"

#include "facebooth/core/error.hpp"
#include "facebooth/landmarks/face_frame.hpp"
#include "facebooth/landmarks/points.hpp"
#include "facebooth/test_support/face_fixture.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <set>

using namespace facebooth;
using regions::Region;
namespace fs = std::filesystem;

namespace {

const test_support::FaceFixture& ict() {
  static const test_support::FaceFixture f = test_support::ictFace();
  return f;
}

struct Selected {
  regions::FaceContext ctx;
  std::map<std::string, Region> parts;
};

std::map<std::string, Region> selectAll(const regions::FaceContext& ctx, const regions::Preset& preset) {
  std::map<std::string, Region> out;
  for (const auto& p : regions::partNames()) out[p] = regions::selectRegion(p, ctx, preset);
  return out;
}

const Selected& ictSelected() {
  static const Selected s = [] {
    Selected out{regions::makeFaceContext(ict().mesh, ict().landmarks, regions::defaultPreset()), {}};
    out.parts = selectAll(out.ctx, regions::defaultPreset());
    return out;
  }();
  return s;
}

// Connected pieces of a vertex set on the surface.
std::vector<std::vector<int>> pieces(const std::vector<int>& set, const regions::FaceContext& ctx) {
  std::set<int> left(set.begin(), set.end());
  std::vector<std::vector<int>> out;
  while (!left.empty()) {
    std::vector<int> piece, stack{*left.begin()};
    left.erase(left.begin());
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      piece.push_back(v);
      for (const int w : ctx.neighbours[static_cast<std::size_t>(v)])
        if (left.erase(w)) stack.push_back(w);
    }
    out.push_back(std::move(piece));
  }
  return out;
}

Eigen::Vector3d centroid(const std::vector<int>& set, const regions::FaceContext& ctx) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const int v : set) c += ctx.V.row(v).transpose();
  return c / static_cast<double>(set.size());
}

std::size_t symmetricDifference(const std::vector<int>& a, const std::vector<int>& b) {
  std::vector<int> d;
  std::set_symmetric_difference(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(d));
  return d.size();
}

}  // namespace

TEST(RegionsIct, EveryPartIsAvailableWithCoresAndTransition) {
  const Selected& s = ictSelected();
  EXPECT_NEAR(s.ctx.scale, s.ctx.iodMm / 63.0, 1e-12);
  EXPECT_GT(s.ctx.iodMm, 55);
  EXPECT_LT(s.ctx.iodMm, 72);
  const std::map<std::string, std::set<std::string>> coreNames{{"eyes", {"right", "left"}},
                                                               {"nose_bridge", {"I", "II"}},
                                                               {"nose_tip", {""}},
                                                               {"alae", {"right", "left"}},
                                                               {"upper_lip", {""}},
                                                               {"lower_lip", {""}},
                                                               {"forehead", {"vertical", "horizontal"}},
                                                               {"masseter", {"right", "left"}},
                                                               {"apple_cheeks", {"right", "left"}},
                                                               {"chin", {""}},
                                                               {"double_chin", {""}}};
  ASSERT_EQ(s.parts.size(), 11u);
  for (const auto& [part, r] : s.parts) {
    SCOPED_TRACE(part);
    EXPECT_EQ(r.part, part);
    ASSERT_TRUE(r.available()) << r.unavailable;
    std::set<std::string> names;
    for (const auto& [name, core] : r.cores) {
      names.insert(name);
      EXPECT_GE(core.size(), 10u) << name;
    }
    EXPECT_EQ(names, coreNames.at(part));
    EXPECT_GE(r.transition.size(), 30u);
    std::cout << "  " << part;
    for (const auto& [name, core] : r.cores) std::cout << " core[" << name << "] " << core.size();
    std::cout << ", transition " << r.transition.size() << "\n";
  }
}

TEST(RegionsIct, SetsAreSortedDisjointAndWeighted) {
  const Selected& s = ictSelected();
  for (const auto& [part, r] : s.parts) {
    SCOPED_TRACE(part);
    std::vector<int> all;
    for (const auto& [name, core] : r.cores) {
      EXPECT_TRUE(std::is_sorted(core.begin(), core.end()));
      EXPECT_EQ(std::adjacent_find(core.begin(), core.end()), core.end());
      all.insert(all.end(), core.begin(), core.end());
      ASSERT_EQ(r.weights.at(name).size(), core.size()) << name;
      double wmax = 0;
      for (const double w : r.weights.at(name)) {
        EXPECT_GT(w, 0.0);
        EXPECT_LE(w, 1.0);
        wmax = std::max(wmax, w);
      }
      EXPECT_DOUBLE_EQ(wmax, 1.0) << name;
    }
    std::sort(all.begin(), all.end());
    EXPECT_EQ(std::adjacent_find(all.begin(), all.end()), all.end()) << "cores overlap";
    EXPECT_EQ(all, r.allCore());
    EXPECT_TRUE(std::is_sorted(r.transition.begin(), r.transition.end()));
    std::vector<int> both;
    std::set_intersection(all.begin(), all.end(), r.transition.begin(), r.transition.end(), std::back_inserter(both));
    EXPECT_TRUE(both.empty()) << "transition holds core vertices";
  }
}

TEST(RegionsIct, CoresAndTransitionAreConnectedAndTheTransitionSurroundsTheCore) {
  const Selected& s = ictSelected();
  const auto& ctx = s.ctx;
  for (const auto& [part, r] : s.parts) {
    SCOPED_TRACE(part);
    std::vector<char> inCore(static_cast<std::size_t>(ctx.V.rows()), 0), inT(inCore.size(), 0);
    for (const int v : r.allCore()) inCore[static_cast<std::size_t>(v)] = 1;
    for (const int v : r.transition) inT[static_cast<std::size_t>(v)] = 1;
    for (const auto& [name, core] : r.cores) {
      const std::size_t n = pieces(core, ctx).size();
      if (part == "forehead" && name == "horizontal")
        EXPECT_LE(n, 2u) << "the two arms";
      else
        EXPECT_EQ(n, 1u) << name;
    }
    if (part == "forehead") {
      EXPECT_EQ(pieces(r.allCore(), ctx).size(), 1u) << "the cross is one piece";
    }
    // Every transition piece borders a core.
    for (const auto& piece : pieces(r.transition, ctx)) {
      bool borders = false;
      for (const int v : piece)
        for (const int w : ctx.neighbours[static_cast<std::size_t>(v)])
          borders = borders || inCore[static_cast<std::size_t>(w)];
      EXPECT_TRUE(borders) << "a stray transition piece of " << piece.size() << " vertices";
    }
    // No core vertex next to a fixed one.
    int touching = 0;
    for (const int v : r.allCore())
      for (const int w : ctx.neighbours[static_cast<std::size_t>(v)])
        touching += !inCore[static_cast<std::size_t>(w)] && !inT[static_cast<std::size_t>(w)];
    EXPECT_EQ(touching, 0);
    // The ring is at least two edges wide: no core vertex within one edge of a fixed vertex's neighbour.
    int thin = 0;
    for (const int v : r.transition)
      if (std::any_of(ctx.neighbours[static_cast<std::size_t>(v)].begin(),
                      ctx.neighbours[static_cast<std::size_t>(v)].end(),
                      [&](int w) { return inCore[static_cast<std::size_t>(w)]; }))
        for (const int w : ctx.neighbours[static_cast<std::size_t>(v)])
          thin += !inCore[static_cast<std::size_t>(w)] && !inT[static_cast<std::size_t>(w)];
    EXPECT_EQ(thin, 0) << "transition vertices next to both the core and a fixed vertex";
  }
}

TEST(RegionsIct, CoresLieNearTheirLandmarks) {
  const Selected& s = ictSelected();
  const auto& ctx = s.ctx;
  const auto P = [&](int i) { return ctx.point(i); };
  const auto bboxCheck = [&](const std::vector<int>& set, double xLo, double xHi, double yLo, double yHi) {
    for (const int v : set) {
      const Eigen::Vector3d p = ctx.V.row(v).transpose();
      if (p.x() < xLo || p.x() > xHi || p.y() < yLo || p.y() > yHi) {
        ADD_FAILURE() << "vertex " << v << " at " << p.transpose() << " outside x [" << xLo << ", " << xHi << "] y ["
                      << yLo << ", " << yHi << "]";
        return;
      }
    }
  };
  const Region& eyes = s.parts.at("eyes");
  bboxCheck(eyes.cores.at("right"), P(36).x() - 3, P(39).x() + 3, P(39).y() - 3, P(38).y() + 10);
  bboxCheck(eyes.cores.at("left"), P(42).x() - 3, P(45).x() + 3, P(42).y() - 3, P(43).y() + 10);
  const Region& bridge = s.parts.at("nose_bridge");
  bboxCheck(bridge.cores.at("I"), P(30).x() - 3.5, P(30).x() + 3.5, P(29).y(), P(27).y());
  bboxCheck(bridge.cores.at("II"), P(30).x() - 3.5, P(30).x() + 3.5, P(30).y(), P(29).y());
  const Region& tip = s.parts.at("nose_tip");
  // Eq. 3.9's core runs from the subnasale up past the tip (the columella and the tip's underside included), so its
  // centroid lies below the tip: it must hold the vertex nearest the tip instead.
  int nearest = 0;
  for (Eigen::Index v = 0; v < ctx.V.rows(); ++v)
    if ((ctx.V.row(v).transpose() - P(30)).norm() < (ctx.V.row(nearest).transpose() - P(30)).norm())
      nearest = static_cast<int>(v);
  EXPECT_TRUE(std::binary_search(tip.cores.at("").begin(), tip.cores.at("").end(), nearest));
  bboxCheck(tip.cores.at(""), P(31).x(), P(35).x(), P(33).y(), P(29).y());
  const Region& alae = s.parts.at("alae");
  EXPECT_LT((centroid(alae.cores.at("right"), ctx) - P(31)).norm(), 8.0);
  EXPECT_LT((centroid(alae.cores.at("left"), ctx) - P(35)).norm(), 8.0);
  bboxCheck(s.parts.at("upper_lip").cores.at(""), P(48).x(), P(54).x(), P(62).y(), P(51).y());
  bboxCheck(s.parts.at("lower_lip").cores.at(""), P(48).x(), P(54).x(), P(57).y(), P(62).y());
  const Region& forehead = s.parts.at("forehead");
  for (const int v : forehead.allCore()) {
    ASSERT_LT(ctx.V(v, 1), P(68).y()) << "the forehead core reaches the hairline";
    ASSERT_GT(ctx.V(v, 1), 0.5 * (P(21).y() + P(22).y()));
  }
  bboxCheck(forehead.allCore(), P(17).x(), P(26).x(), P(21).y(), P(68).y());
  // The vertical bar's geometry for the operator: its centre line is the nasion's x, and the bar proper (narrower
  // than the vertical core, which also holds the corner fillets) is part of that core.
  ASSERT_EQ(forehead.geometry.count("vertical_bar_x"), 1u);
  ASSERT_EQ(forehead.geometry.count("vertical_bar_half_width"), 1u);
  EXPECT_DOUBLE_EQ(forehead.geometry.at("vertical_bar_x"), P(27).x());
  const double hw = forehead.geometry.at("vertical_bar_half_width");
  EXPECT_GT(hw, 5.0);
  double widest = 0;
  for (const int v : forehead.cores.at("vertical")) widest = std::max(widest, std::abs(ctx.V(v, 0) - P(27).x()));
  EXPECT_GT(widest, hw) << "the fillets widen the vertical core beyond the bar";
  EXPECT_TRUE(s.parts.at("chin").geometry.empty());
  const Region& masseter = s.parts.at("masseter");
  EXPECT_LT((centroid(masseter.cores.at("right"), ctx) - 0.5 * (P(3) + P(4))).norm(), 20.0);
  EXPECT_LT((centroid(masseter.cores.at("left"), ctx) - 0.5 * (P(13) + P(12))).norm(), 20.0);
  const Region& cheeks = s.parts.at("apple_cheeks");
  const double r = regions::defaultPreset().get("apple_cheeks.radius_mm") * ctx.scale;
  for (const auto& [name, centre] : {std::pair{std::string("right"), 73}, std::pair{std::string("left"), 74}})
    for (const int v : cheeks.cores.at(name))
      ASSERT_LT((ctx.V.row(v).head<2>().transpose() - P(centre).head<2>()).norm(), r) << name;
  EXPECT_LT((centroid(s.parts.at("chin").cores.at(""), ctx) - P(8)).norm(), 15.0);
  EXPECT_LT((centroid(s.parts.at("double_chin").cores.at(""), ctx) - P(75)).norm(), 12.0);
}

TEST(RegionsIct, AScaledFaceSelectsTheSameVertices) {
  test_support::FaceFixture big = ict();
  const double k = 1.2;
  big.mesh.V *= k;
  for (auto& p : big.landmarks.points) p.rigMm *= k;
  big.landmarks.frame.t *= k;  // face = R (k rig) + k t = k (R rig + t)
  const regions::FaceContext ctx = regions::makeFaceContext(big.mesh, big.landmarks, regions::defaultPreset());
  EXPECT_NEAR(ctx.scale, k * ictSelected().ctx.scale, 1e-9);
  for (const auto& [part, r] : selectAll(ctx, regions::defaultPreset())) {
    SCOPED_TRACE(part);
    const Region& ref = ictSelected().parts.at(part);
    ASSERT_TRUE(r.available()) << r.unavailable;
    for (const auto& [name, core] : r.cores) EXPECT_LE(symmetricDifference(core, ref.cores.at(name)), 1u) << name;
    EXPECT_LE(symmetricDifference(r.transition, ref.transition), 2u);
  }
}

TEST(RegionsIct, AMirroredFaceGivesMirroredRegions) {
  const test_support::FaceFixture m = test_support::mirrored(ict());
  const regions::FaceContext ctx = regions::makeFaceContext(m.mesh, m.landmarks, regions::defaultPreset());
  const auto mirroredParts = selectAll(ctx, regions::defaultPreset());
  for (const auto& [part, r] : mirroredParts) {
    SCOPED_TRACE(part);
    const Region& ref = ictSelected().parts.at(part);
    ASSERT_TRUE(r.available()) << r.unavailable;
    // Vertex i of the mirror is the mirror image of vertex i: the right core of the mirror is the left one of the
    // original.
    for (const auto& [name, core] : r.cores) {
      const std::string other = name == "right" ? "left" : name == "left" ? "right" : name;
      const auto& refCore = ref.cores.at(other);
      EXPECT_LE(symmetricDifference(core, refCore), 2 + refCore.size() / 50) << name;
    }
    EXPECT_LE(symmetricDifference(r.transition, ref.transition), 4 + ref.transition.size() / 50);
  }
}

TEST(RegionsIct, AnUnusableLandmarkDisablesOnlyItsParts) {
  test_support::FaceFixture f = ict();
  f.landmarks[landmarks::pt::kPronasale].confidence = 0;     // unusable
  f.landmarks[landmarks::pt::kMalarLeft].confidence = 0.05;  // below the preset's 0.1
  const regions::FaceContext ctx = regions::makeFaceContext(f.mesh, f.landmarks, regions::defaultPreset());
  const auto parts = selectAll(ctx, regions::defaultPreset());
  for (const auto& [part, r] : parts) {
    SCOPED_TRACE(part);
    if (part == "nose_bridge" || part == "nose_tip") {
      EXPECT_FALSE(r.available());
      EXPECT_NE(r.unavailable.find("landmark 30 (pronasale)"), std::string::npos) << r.unavailable;
      EXPECT_NE(r.unavailable.find("missing"), std::string::npos) << r.unavailable;
      EXPECT_TRUE(r.cores.empty());
      EXPECT_TRUE(r.transition.empty());
    } else if (part == "apple_cheeks") {
      EXPECT_FALSE(r.available());
      EXPECT_NE(r.unavailable.find("landmark 74 (malar_l)"), std::string::npos) << r.unavailable;
      EXPECT_NE(r.unavailable.find("confidence"), std::string::npos) << r.unavailable;
    } else {
      EXPECT_TRUE(r.available()) << r.unavailable;
    }
  }
  EXPECT_THROW(regions::selectRegion("ears", ctx, regions::defaultPreset()), InvalidInputError);
}

// A jaw point past the scan's edge (a face turned or seated off the axis leaves a jaw angle unlit, and its hole fit
// lies beyond the surface: fran360 seated 40 mm off the axis, the posed fran_cut scans): the masseter's core on that
// side grows from its other jaw point and a note says so; only with both past the scan is the part unavailable,
// naming the first. Until session 28 one point out of reach made the masseter unavailable.
TEST(RegionsIct, AMasseterJawPointPastTheScanLeavesThePartAvailable) {
  const regions::Preset& preset = regions::defaultPreset();
  const Region before = ictSelected().parts.at("masseter");
  test_support::FaceFixture f = ict();
  const Eigen::Vector3d out = f.landmarks.frame.R.transpose() * Eigen::Vector3d(-25.0, 0.0, 0.0);  // subject's right
  f.landmarks[3].rigMm += out;
  {
    const regions::FaceContext ctx = regions::makeFaceContext(f.mesh, f.landmarks, preset);
    const Region r = regions::selectRegion("masseter", ctx, preset);
    ASSERT_TRUE(r.available()) << r.unavailable;
    const auto note = std::find_if(r.notes.begin(), r.notes.end(), [](const std::string& n) {
      return n.find("point 3") != std::string::npos && n.find("grown from its other landmark") != std::string::npos;
    });
    EXPECT_NE(note, r.notes.end());
    EXPECT_FALSE(r.cores.at("right").empty());
    EXPECT_EQ(r.cores.at("left"), before.cores.at("left"));  // the other side is untouched
    const Eigen::Vector3d c = centroid(r.cores.at("right"), ctx);
    EXPECT_LT((c - ctx.point(4)).norm(), 25.0);
  }
  f.landmarks[4].rigMm += out;
  const regions::FaceContext ctx = regions::makeFaceContext(f.mesh, f.landmarks, preset);
  const Region r = regions::selectRegion("masseter", ctx, preset);
  EXPECT_FALSE(r.available());
  EXPECT_NE(r.unavailable.find("of point 3"), std::string::npos) << r.unavailable;
  EXPECT_TRUE(r.cores.empty());
}

TEST(RegionsIct, AnEmptyBoxMakesThePartUnavailable) {
  regions::Preset p = regions::defaultPreset();
  p.values["chin.below_mm"] = -30;  // the box's bottom above its top (y8 + 30 < y < y8 + 14)
  const regions::FaceContext ctx = regions::makeFaceContext(ict().mesh, ict().landmarks, p);
  const Region r = regions::selectRegion("chin", ctx, p);
  EXPECT_FALSE(r.available());
  EXPECT_NE(r.unavailable.find("empty"), std::string::npos) << r.unavailable;
  EXPECT_NE(r.unavailable.find("chin core"), std::string::npos) << r.unavailable;
  EXPECT_TRUE(r.cores.empty());
  EXPECT_TRUE(regions::selectRegion("double_chin", ctx, p).available());
}

TEST(RegionsIct, TheFaceContextNeedsAFrameAndTheEyes) {
  test_support::FaceFixture f = ict();
  f.landmarks.hasFrame = false;
  EXPECT_THROW(regions::makeFaceContext(f.mesh, f.landmarks, regions::defaultPreset()), InvalidInputError);
  f = ict();
  f.landmarks[40].source = landmarks::Source::Missing;
  try {
    regions::makeFaceContext(f.mesh, f.landmarks, regions::defaultPreset());
    ADD_FAILURE() << "no exception";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("40"), std::string::npos) << e.what();
  }
  const regions::FaceContext ctx = regions::makeFaceContext(ict().mesh, ict().landmarks, regions::defaultPreset());
  EXPECT_TRUE(ctx.usable(30));
  EXPECT_EQ(ctx.V.rows(), ict().mesh.V.rows());
  EXPECT_NEAR(ctx.point(27).norm(), 0.0, 1e-3) << "the face frame's origin is the nasion";
}

// A vertex the transition box leaves out (here: its normal turned away, as at a ragged scan edge) while all its
// neighbours are in the part would be pinned inside the moving band: it joins the transition. A larger patch left
// out the same way (a ring of 30 vertices and more) stays fixed.
TEST(RegionsIct, AFixedIslandInsideThePartJoinsTheTransition) {
  const regions::Preset& preset = regions::defaultPreset();
  regions::FaceContext ctx = regions::makeFaceContext(ict().mesh, ict().landmarks, preset);
  const Region before = regions::selectRegion("chin", ctx, preset);
  ASSERT_TRUE(before.available());
  // A transition vertex beyond the ring around the core (there only the box selects) whose neighbours' neighbours
  // are all in the transition too.
  const auto inT = [](const Region& r, int v) { return std::binary_search(r.transition.begin(), r.transition.end(), v); };
  std::vector<double> dist(static_cast<std::size_t>(ctx.V.rows()), std::numeric_limits<double>::infinity());
  for (const int v : before.allCore()) dist[static_cast<std::size_t>(v)] = 0;
  regions::edgePathDistances(ctx, dist);
  const double ring = ctx.mm(preset.get("general.ring_mm"));
  int island = -1;
  for (const int v : before.transition) {
    bool deep = dist[static_cast<std::size_t>(v)] > ring + 3;
    for (const int w : ctx.neighbours[static_cast<std::size_t>(v)])
      for (const int u : ctx.neighbours[static_cast<std::size_t>(w)]) deep = deep && inT(before, u);
    if (deep) {
      island = v;
      break;
    }
  }
  ASSERT_GE(island, 0);
  ctx.N.row(island) = -ctx.N.row(island);
  const Region one = regions::selectRegion("chin", ctx, preset);
  EXPECT_TRUE(inT(one, island)) << "the island vertex " << island << " stays fixed";
  bool noted = false;
  for (const std::string& n : one.notes) noted = noted || n.find("enclosed fixed piece") != std::string::npos;
  EXPECT_TRUE(noted);
  // The vertex and its 2-ring turned away: too large to be an island (the rings hold well over 10 vertices).
  std::vector<int> patch{island};
  for (int rings = 0; rings < 2; ++rings) {
    const std::vector<int> frontier = patch;
    for (const int v : frontier)
      for (const int w : ctx.neighbours[static_cast<std::size_t>(v)])
        if (std::find(patch.begin(), patch.end(), w) == patch.end()) patch.push_back(w);
  }
  ASSERT_GT(patch.size(), 10u);
  for (const int v : patch)
    if (v != island) ctx.N.row(v) = -ctx.N.row(v);
  const Region many = regions::selectRegion("chin", ctx, preset);
  EXPECT_FALSE(inT(many, island)) << "a patch of " << patch.size() << " vertices joined the transition";
}

TEST(RegionsIct, TheLipLinesRunThroughTheLipPoints) {
  const regions::FaceContext ctx = regions::makeFaceContext(ict().mesh, ict().landmarks, regions::defaultPreset());
  const regions::LipLines l = regions::lipLines(ctx);
  const auto P = [&](int i) { return ctx.point(i); };
  EXPECT_EQ(l.upperBorder.nodes.size(), 7u);
  EXPECT_EQ(l.contact.nodes.size(), 7u);
  EXPECT_EQ(l.lowerBorder.nodes.size(), 7u);
  EXPECT_NEAR(l.upperBorder.at(P(51).x()), P(51).y(), 1e-9);
  EXPECT_NEAR(l.lowerBorder.at(P(57).x()), P(57).y(), 1e-9);
  // The contact line passes through the mean of the inner points facing each other.
  const Eigen::Vector3d c = 0.5 * (P(62) + P(66));
  EXPECT_NEAR(l.contact.at(c.x()), c.y(), 1e-9);
  // Linear between nodes, flat beyond the corners; the three lines meet at the corners and stack between them.
  const Eigen::Vector3d m = 0.5 * (P(50) + P(51));
  EXPECT_NEAR(l.upperBorder.at(m.x()), m.y(), 1e-9);
  EXPECT_DOUBLE_EQ(l.contact.at(P(48).x() - 10), P(48).y());
  EXPECT_DOUBLE_EQ(l.lowerBorder.at(P(54).x() + 10), P(54).y());
  for (double x = P(50).x(); x <= P(52).x(); x += 0.5) {
    EXPECT_GT(l.upperBorder.at(x), l.contact.at(x)) << x;
    EXPECT_GT(l.contact.at(x), l.lowerBorder.at(x)) << x;
  }
  // An unusable inner point leaves its pair's node at the other point; a missing lip corner is an error.
  test_support::FaceFixture f = ict();
  f.landmarks[66].source = landmarks::Source::Missing;
  const regions::FaceContext no66 = regions::makeFaceContext(f.mesh, f.landmarks, regions::defaultPreset());
  EXPECT_NEAR(regions::lipLines(no66).contact.at(P(62).x()), P(62).y(), 1e-9);
  f.landmarks[48].source = landmarks::Source::Missing;
  const regions::FaceContext no48 = regions::makeFaceContext(f.mesh, f.landmarks, regions::defaultPreset());
  EXPECT_THROW(regions::lipLines(no48), InvalidInputError);
}

TEST(RegionsIct, TheForeheadCoreKeepsAwayFromTheScanEdge) {
  // The head cut 25 mm below the hairline, as a booth scan ends at the hair: the forehead is still available, its
  // core keeps forehead.scan_edge_margin_mm from the new open edge, the transition reaches it.
  test_support::FaceFixture f = ict();
  const double cutY = f.landmarks.faceMm(landmarks::pt::kHairlineCentre).y() - 25;
  std::vector<int> keep;
  for (Eigen::Index i = 0; i < f.mesh.F.rows(); ++i) {
    bool above = false;
    for (int k = 0; k < 3; ++k)
      above = above || f.landmarks.frame.toFace(f.mesh.V.row(f.mesh.F(i, k)).transpose()).y() > cutY;
    if (!above) keep.push_back(static_cast<int>(i));
  }
  MatX3i F(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t i = 0; i < keep.size(); ++i) F.row(static_cast<Eigen::Index>(i)) = f.mesh.F.row(keep[i]);
  f.mesh.F = F;
  f.mesh.TC.resize(0, 2);
  f.mesh.FTC.resize(0, 3);
  const regions::FaceContext ctx = regions::makeFaceContext(f.mesh, f.landmarks, regions::defaultPreset());
  const Region r = regions::selectRegion("forehead", ctx, regions::defaultPreset());
  ASSERT_TRUE(r.available()) << r.unavailable;
  std::map<std::pair<int, int>, int> edges;
  for (Eigen::Index i = 0; i < F.rows(); ++i)
    for (int k = 0; k < 3; ++k) ++edges[{std::min(F(i, k), F(i, (k + 1) % 3)), std::max(F(i, k), F(i, (k + 1) % 3))}];
  std::vector<int> boundary;
  for (const auto& [e, n] : edges)
    if (n == 1 && ctx.V(e.first, 1) > cutY - 5) boundary.push_back(e.first);  // the cut, not the kit's other edges
  ASSERT_FALSE(boundary.empty());
  const double margin = regions::defaultPreset().get("forehead.scan_edge_margin_mm") * ctx.scale;
  double nearest = 1e9;
  for (const int v : r.allCore())
    for (const int b : boundary) nearest = std::min(nearest, (ctx.V.row(v) - ctx.V.row(b)).norm());
  EXPECT_GT(nearest, 0.8 * margin);
  EXPECT_LT(nearest, 2.0 * margin) << "the core should still reach close to the margin";
  const bool noted = std::any_of(r.notes.begin(), r.notes.end(),
                                 [](const std::string& n) { return n.find("scan's edge") != std::string::npos; });
  EXPECT_TRUE(noted);
}

TEST(RegionsIct, GeometrySlidersChangeTheirParts) {
  const Selected& s = ictSelected();
  const auto& preset = regions::defaultPreset();
  const Region small = regions::selectRegion("apple_cheeks", s.ctx, preset, {{"radius", 7.0}});
  const Region large = regions::selectRegion("apple_cheeks", s.ctx, preset, {{"radius", 15.0}});
  ASSERT_TRUE(small.available());
  ASSERT_TRUE(large.available());
  EXPECT_LT(small.cores.at("right").size() * 2, large.cores.at("right").size());
  const Region eyes0 = s.parts.at("eyes");
  const Region eyes3 = regions::selectRegion("eyes", s.ctx, preset, {{"size", 3.0}});
  EXPECT_EQ(eyes3.cores.at("right"), eyes0.cores.at("right")) << "the size slider widens the transition only";
  EXPECT_GT(eyes3.transition.size(), eyes0.transition.size());
  EXPECT_THROW(regions::selectRegion("apple_cheeks", s.ctx, preset, {{"radius", -1.0}}), InvalidInputError);
}

// ---- the preset -------------------------------------------------------------------------------------------------

class PresetFile : public ::testing::Test {
 protected:
  fs::path write(const std::string& text) {
    const fs::path p = fs::temp_directory_path() /
                       ("regions_preset_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++) + ".json");
    std::ofstream(p) << text;
    files_.push_back(p);
    return p;
  }
  void TearDown() override {
    for (const auto& f : files_) fs::remove(f);
  }
  static void expectFileError(const fs::path& file, const std::string& needle) {
    try {
      regions::readPreset(file);
      ADD_FAILURE() << "no exception, expected one naming " << needle;
    } catch (const FileError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(file.filename().string()), std::string::npos) << e.what();
    }
  }
  std::vector<fs::path> files_;
  int counter_ = 0;
};

TEST_F(PresetFile, TheBuiltInPresetHasEveryConstantWithItsUnit) {
  const regions::Preset& p = regions::defaultPreset();
  EXPECT_EQ(p.name, "paper");
  EXPECT_DOUBLE_EQ(p.referenceIodMm, 63.0);
  EXPECT_DOUBLE_EQ(p.get("nose_bridge.half_width_mm"), 3.0);           // eq. 3.4
  EXPECT_DOUBLE_EQ(p.get("nose_bridge.z_back_mm"), 20.0);              // eq. 3.4
  EXPECT_DOUBLE_EQ(p.get("nose_tip.transition_half_width_mm"), 10.0);  // eq. 3.10
  EXPECT_DOUBLE_EQ(p.get("upper_lip.z_half_mm"), 40.0);                // eq. 3.11
  EXPECT_DOUBLE_EQ(p.get("lower_lip.transition_below_mm"), 4.0);       // eq. 3.14
  EXPECT_EQ(p.units.size(), p.values.size());
  EXPECT_EQ(p.units.at("eyes.max_facing_deg"), "deg");
  EXPECT_EQ(p.units.at("eyes.a"), "1");
  EXPECT_EQ(p.units.at("eyes.x0_mm"), "mm");
  for (const auto& part : regions::partNames()) EXPECT_TRUE(p.values.count(part + ".max_facing_deg")) << part;
  EXPECT_THROW(p.get("nose_bridge.banana_mm"), InvalidInputError);
}

TEST_F(PresetFile, APartialFileOverridesOnlyItsKeys) {
  const fs::path f = write(R"({"name": "wide", "nose_bridge": {"half_width_mm": 4.5,
                               "transition_half_width_mm": {"value": 18, "unit": "mm", "comment": "wider"}},
                               "reference_iod_mm": 60})");
  const regions::Preset p = regions::readPreset(f);
  EXPECT_EQ(p.name, "wide");
  EXPECT_DOUBLE_EQ(p.get("nose_bridge.half_width_mm"), 4.5);
  EXPECT_DOUBLE_EQ(p.get("nose_bridge.transition_half_width_mm"), 18.0);
  EXPECT_DOUBLE_EQ(p.referenceIodMm, 60.0);
  EXPECT_DOUBLE_EQ(p.get("nose_tip.z_half_mm"), regions::defaultPreset().get("nose_tip.z_half_mm"));
  EXPECT_EQ(p.values.size(), regions::defaultPreset().values.size());
}

TEST_F(PresetFile, BadFilesAreRefusedNamingTheKey) {
  expectFileError(write(R"({"nose_bridge": {"banana_mm": 3}})"), "nose_bridge.banana_mm");
  expectFileError(write(R"({"ears": {"half_width_mm": 3}})"), "ears.half_width_mm");
  expectFileError(write(R"({"ears": 3})"), "ears");
  expectFileError(write(R"({"nose_bridge": {"half_width_mm": "three"}})"), "nose_bridge.half_width_mm");
  expectFileError(write(R"({"nose_bridge": {"half_width_mm": {"value": 3, "unit": "cm"}}})"), "unit \"cm\"");
  expectFileError(write(R"({"nose_bridge": {"half_width_mm": -3}})"), "must be positive");
  expectFileError(write(R"({"eyes": {"max_facing_deg": 200}})"), "eyes.max_facing_deg");
  expectFileError(write(R"({"nose_bridge": {"half_width_mm": {"unit": "mm"}}})"), "no \"value\"");
  expectFileError(write(R"({"nose_bridge": )"), "malformed JSON");
  expectFileError(fs::temp_directory_path() / "regions_preset_that_does_not_exist.json", "cannot open");
}

// ---- the fixture (tests/support) --------------------------------------------------------------------------------

TEST(FaceFixture, IctFaceHasEveryPointAndAFrame) {
  const auto& f = ict();
  EXPECT_EQ(f.mesh.V.rows(), 26719);
  EXPECT_TRUE(f.landmarks.hasFrame);
  for (int i = 0; i < landmarks::kPointCount; ++i) EXPECT_TRUE(f.landmarks[i].usable()) << i;
  EXPECT_LT(f.landmarks.faceMm(36).x(), f.landmarks.faceMm(45).x()) << "the subject's right eye at -x";
  EXPECT_GT(f.landmarks.faceMm(30).z(), 10.0) << "the nose tip in front of the nasion";
  EXPECT_EQ(f.landmarks[0].source, landmarks::Source::Detected);
  EXPECT_EQ(f.landmarks[landmarks::pt::kMalarLeft].source, landmarks::Source::Estimated);
}

TEST(FaceFixture, MirroredSwapsTheSidesAndTwiceIsTheIdentity) {
  const auto& f = ict();
  const auto m = test_support::mirrored(f);
  ASSERT_EQ(m.mesh.V.rows(), f.mesh.V.rows());
  const Eigen::Vector3d a = m.landmarks.faceMm(36), b = f.landmarks.faceMm(45);
  EXPECT_NEAR(a.x(), -b.x(), 1e-9);
  EXPECT_NEAR(a.y(), b.y(), 1e-9);
  EXPECT_NEAR(a.z(), b.z(), 1e-9);
  const Eigen::Vector3d v0 = m.landmarks.frame.toFace(m.mesh.V.row(100).transpose());
  const Eigen::Vector3d w0 = f.landmarks.frame.toFace(f.mesh.V.row(100).transpose());
  EXPECT_NEAR(v0.x(), -w0.x(), 1e-9);
  EXPECT_NEAR(v0.y(), w0.y(), 1e-9);
  EXPECT_EQ(m.mesh.F(5, 0), f.mesh.F(5, 0));
  EXPECT_EQ(m.mesh.F(5, 1), f.mesh.F(5, 2)) << "triangles reversed";
  EXPECT_EQ(m.landmarks[landmarks::pt::kEarlobeRight].confidence, f.landmarks[landmarks::pt::kEarlobeLeft].confidence);
  // Normals still point outward: the mirrored area-weighted normal of a vertex is the mirror of the original's.
  const MatX3d nf = vertexNormals(f.mesh), nm = vertexNormals(m.mesh);
  const Eigen::Vector3d n1 = f.landmarks.frame.R * nf.row(200).transpose();
  const Eigen::Vector3d n2 = m.landmarks.frame.R * nm.row(200).transpose();
  EXPECT_NEAR(n2.x(), -n1.x(), 1e-9);
  EXPECT_NEAR(n2.z(), n1.z(), 1e-9);
  // The mirrored set's own frame fit is the frame kept.
  const landmarks::FaceFrame refit = landmarks::fitFaceFrame(m.landmarks);
  EXPECT_LT((refit.R - f.landmarks.frame.R).norm(), 1e-6);
  EXPECT_LT((refit.t - f.landmarks.frame.t).norm(), 1e-4);
  const auto twice = test_support::mirrored(m);
  EXPECT_LT((twice.mesh.V - f.mesh.V).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_EQ(twice.mesh.F, f.mesh.F);
  for (int i = 0; i < landmarks::kPointCount; ++i)
    EXPECT_LT((twice.landmarks[i].rigMm - f.landmarks[i].rigMm).norm(), 1e-9) << i;
}
