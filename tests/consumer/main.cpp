// A consumer of the installed (or added) rlfd package: includes everything and uses a little of each module.
#include <rlfd/rlfd.hpp>

#include <cmath>
#include <cstdio>

int main() {
  static_assert(RLFD_VERSION_MAJOR == rlfd::kVersion.major, "version macros and constants agree");

  // core: the product of two 2-D Gaussians (Eq. 4) equals the textbook result for equal covariances.
  const rlfd::Gaussian<double, 2> a(Eigen::Vector2d(0.0, 0.0), Eigen::Matrix2d::Identity());
  const rlfd::Gaussian<double, 2> b(Eigen::Vector2d(2.0, 0.0), Eigen::Matrix2d::Identity());
  const rlfd::Gaussian<double, 2> factors[] = {a, b};
  const rlfd::Gaussian<double, 2> product = rlfd::gaussian_product(factors, 2);
  const bool product_ok =
      std::abs(product.mean()(0) - 1.0) < 1e-12 && std::abs(product.covariance()(0, 0) - 0.5) < 1e-12;

  // robot: the YuMi TCP at the zero configuration.
  const rlfd::SerialChain<rlfd::YumiLeftArm, double> arm;
  rlfd::SerialChain<rlfd::YumiLeftArm, double>::Data data;
  arm.forward_kinematics(Eigen::Matrix<double, 7, 1>::Zero(), data);

  std::printf("rlfd %d.%d.%d: product %s, YuMi TCP at q=0: %.4f %.4f %.4f\n", rlfd::kVersion.major,
              rlfd::kVersion.minor, rlfd::kVersion.patch, product_ok ? "ok" : "WRONG", data.p_tool.x(), data.p_tool.y(),
              data.p_tool.z());
  return product_ok && data.p_tool.allFinite() ? 0 : 1;
}
