#include "render/camera.hpp"

#include <gtest/gtest.h>

#include <random>

namespace chaindyn::render {
namespace {

TEST(Camera, ViewMatrixIsARigidTransformLookingAtTheTarget) {
  const Camera c{Vector3d(2, -1, 1.5), Vector3d(0.1, 0.2, 0.3), Vector3d::UnitZ(), 50};
  const Eigen::Matrix4d V = ViewMatrix(c);
  const Matrix3d R = V.topLeftCorner<3, 3>();
  EXPECT_LT((R * R.transpose() - Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  // the target lies on the -z axis of the eye frame at its distance; the camera is the origin
  const Eigen::Vector4d t = V * c.target.homogeneous();
  EXPECT_NEAR(t.x(), 0, 1e-12);
  EXPECT_NEAR(t.y(), 0, 1e-12);
  EXPECT_NEAR(-t.z(), (c.target - c.position).norm(), 1e-12);
  EXPECT_LT((V * c.position.homogeneous()).head<3>().norm(), 1e-12);
  // world up projects upwards in the image
  const auto a = ProjectToPixel(c, 640, 480, c.target), b = ProjectToPixel(c, 640, 480, c.target + 0.1 * Vector3d::UnitZ());
  EXPECT_NEAR(a.x(), 320, 1e-9);
  EXPECT_NEAR(a.y(), 240, 1e-9);
  EXPECT_LT(b.y(), a.y());
}

TEST(Camera, ProjectionMatrixMapsTheFrustumToTheUnitCube) {
  const Eigen::Matrix4d P = ProjectionMatrix(60, 1.5, 0.1, 10);
  auto ndc = [&](const Eigen::Vector3d& e) {
    const Eigen::Vector4d c = P * e.homogeneous();
    return (c.head<3>() / c.w()).eval();
  };
  EXPECT_NEAR(ndc(Vector3d(0, 0, -0.1)).z(), -1, 1e-12);
  EXPECT_NEAR(ndc(Vector3d(0, 0, -10)).z(), 1, 1e-12);
  const double t = std::tan(M_PI / 6);  // half of 60 degrees
  EXPECT_NEAR(ndc(Vector3d(0, 2 * t, -2)).y(), 1, 1e-12);
  EXPECT_NEAR(ndc(Vector3d(1.5 * 2 * t, 0, -2)).x(), 1, 1e-12);
}

TEST(Camera, AutoCameraFitsTheBoxInsideTheMarginsAndCentresIt) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> U(-1, 1), S(0.05, 2);
  for (int trial = 0; trial < 20; ++trial) {
    const Vector3d lo(U(rng), U(rng), U(rng));
    const Eigen::AlignedBox3d box(lo, lo + Vector3d(S(rng), S(rng), S(rng)));
    for (double aspect : {4.0 / 3, 1.0, 0.5}) {
      const int w = 480, h = static_cast<int>(480 / aspect);
      const Camera c = AutoCamera(box, double(w) / h);
      double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
      for (int k = 0; k < 8; ++k) {
        const auto p = ProjectToPixel(c, w, h, box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
        x0 = std::min(x0, p.x()), x1 = std::max(x1, p.x()), y0 = std::min(y0, p.y()), y1 = std::max(y1, p.y());
      }
      // inside the 8% margins, touching them on at least one axis, centred
      EXPECT_GE(x0, 0.08 * w - 1e-6);
      EXPECT_LE(x1, 0.92 * w + 1e-6);
      EXPECT_GE(y0, 0.08 * h - 1e-6);
      EXPECT_LE(y1, 0.92 * h + 1e-6);
      EXPECT_TRUE(x1 - x0 > 0.84 * w - 2 || y1 - y0 > 0.84 * h - 2) << x0 << " " << x1 << " " << y0 << " " << y1;
      EXPECT_NEAR(0.5 * (x0 + x1), 0.5 * w, 0.01 * w);
      EXPECT_NEAR(0.5 * (y0 + y1), 0.5 * h, 0.01 * h);
      // a 3/4 view from above: camera higher than the target, in the +x +y quadrant
      const Vector3d d = c.position - c.target;
      EXPECT_GT(d.z(), 0);
      EXPECT_GT(d.x(), 0);
      EXPECT_GT(d.y(), 0);
    }
  }
}

TEST(Camera, DegenerateBoxesStillGiveAValidCamera) {
  for (const Eigen::AlignedBox3d& b : {Eigen::AlignedBox3d(), Eigen::AlignedBox3d(Vector3d::Zero(), Vector3d::Zero())}) {
    const Camera c = AutoCamera(b, 1.5);
    EXPECT_NO_THROW(CheckCamera(c));
    EXPECT_TRUE(c.position.allFinite());
  }
}

}  // namespace
}  // namespace chaindyn::render
