// Library results for the Python bindings' tests that the `rlfd` tool does not print, one number per token in
// shortest exact form (std::to_chars), so the tests compare the bindings with the library bit for bit.
//   rlfd_python_test_helper capsules SIDE Q1..Q7 QD1..QD7   -> 8 lines: a b radius velocity_a omega
//   rlfd_python_test_helper gmr MODEL T                      -> mean, covariance (row-major), dmean/dt of a gmm model
#include "rlfd/io/csv.hpp"
#include "rlfd/io/model_io.hpp"
#include "rlfd/learn/gmr.hpp"
#include "rlfd/robot/dh_chain.hpp"
#include "rlfd/robot/yumi.hpp"

#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

namespace {

template <typename Derived>
void print_all(const Eigen::MatrixBase<Derived>& m) {
  for (Eigen::Index r = 0; r < m.rows(); ++r)
    for (Eigen::Index c = 0; c < m.cols(); ++c) std::cout << ' ' << rlfd::format_number(static_cast<double>(m(r, c)));
}

template <typename Model>
int capsules(const std::vector<double>& v) {
  using Chain = rlfd::SerialChain<Model, double>;
  const Chain chain;
  typename Chain::Data data;
  typename Chain::JointVector q, qd;
  for (int i = 0; i < 7; ++i) {
    q(i) = v[static_cast<std::size_t>(i)];
    qd(i) = v[static_cast<std::size_t>(i) + 7];
  }
  chain.forward_kinematics(q, data);
  chain.frame_velocities(qd, data);
  for (int c = 0; c < Chain::num_capsules; ++c) {
    Eigen::Vector3d a, b;
    chain.capsule_segment(data, c, a, b);
    const int f = chain.capsule_frame(c);
    print_all(a.transpose());
    print_all(b.transpose());
    std::cout << ' ' << rlfd::format_number(chain.capsule_radius(c));
    print_all(chain.point_velocity(data, f, a).transpose());
    print_all(data.w[static_cast<std::size_t>(f)].transpose());
    std::cout << '\n';
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> a(argv + 1, argv + argc);
  if (a.size() == 16 && a[0] == "capsules") {
    std::vector<double> v;
    for (std::size_t i = 2; i < 16; ++i) v.push_back(std::stod(a[i]));
    return a[1] == "left" ? capsules<rlfd::YumiLeftArm>(v) : capsules<rlfd::YumiRightArm>(v);
  }
  if (a.size() == 3 && a[0] == "gmr") {
    const rlfd::ModelFile file = rlfd::load_model(a[1]);
    const rlfd::GaussianMixture<double> g = rlfd::gmm_from_model_file(file, a[1]);
    std::vector<int> out;
    for (int d = 1; d < g.dim(); ++d) out.push_back(d);
    const rlfd::Gmr<double> gmr(g, {0}, out);
    auto ws = gmr.make_workspace();
    Eigen::VectorXd x(1), mean(g.dim() - 1);
    Eigen::MatrixXd cov(g.dim() - 1, g.dim() - 1), jac(g.dim() - 1, 1);
    x(0) = std::stod(a[2]);
    gmr.predict(x, mean, cov, jac, ws);
    print_all(mean.transpose());
    std::cout << '\n';
    print_all(cov);
    std::cout << '\n';
    print_all(jac.transpose());
    std::cout << '\n';
    return 0;
  }
  std::cerr << "usage: rlfd_python_test_helper capsules left|right Q1..Q7 QD1..QD7 | gmr MODEL T\n";
  return 2;
}
