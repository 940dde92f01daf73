#include "facebooth/core/error.hpp"
#include "facebooth/core/mesh.hpp"
#include "facebooth/core/result.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace facebooth {
namespace {

Mesh unitSquare() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  return m;
}

TEST(Mesh, AreaBoundsAndNormalsOfASquare) {
  const Mesh m = unitSquare();
  EXPECT_DOUBLE_EQ(surfaceArea(m), 1.0);
  const Aabb b = bounds(m);
  EXPECT_EQ(b.extent(), Eigen::Vector3d(1, 1, 0));
  const MatX3d n = vertexNormals(m);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(n(i, 2), 1.0, 1e-12);
}

TEST(Mesh, ValidateNamesTheProblem) {
  Mesh m = unitSquare();
  EXPECT_NO_THROW(validate(m));
  m.V(2, 1) = std::numeric_limits<double>::quiet_NaN();
  try {
    validate(m);
    FAIL() << "NaN vertex accepted";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("vertex 2"), std::string::npos) << e.what();
  }
  m = unitSquare();
  m.F(1, 2) = 7;
  EXPECT_THROW(validate(m), InvalidInputError);
  EXPECT_THROW(validate(Mesh{}), InvalidInputError);
}

TEST(Mesh, TransformScalesRotatesAndTranslates) {
  Mesh m = unitSquare();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  transform(m, R, Eigen::Vector3d(10, 0, 0), 2.0);
  EXPECT_NEAR(m.V(1, 0), 10.0, 1e-12);  // (1,0,0) -> rotate (0,1,0) -> scale (0,2,0) -> +10 x
  EXPECT_NEAR(m.V(1, 1), 2.0, 1e-12);
  EXPECT_NEAR(surfaceArea(m), 4.0, 1e-12);
}

TEST(Result, CarriesValueOrError) {
  Result<int> good = 3;
  ASSERT_TRUE(good.ok());
  EXPECT_EQ(*good, 3);
  Result<int> bad = makeError(Errc::Busy, "line 17 on gpiochip0 is held by another process");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.error().code, Errc::Busy);
  EXPECT_EQ(bad.error().what(), "busy: line 17 on gpiochip0 is held by another process");
  Status s;
  EXPECT_TRUE(s.ok());
}

}  // namespace
}  // namespace facebooth
