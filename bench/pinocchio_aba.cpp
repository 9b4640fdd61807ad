// Pinocchio's own ABA on the FARA-AT2 model (Table 1), a million calls in a C++ loop: the C++
// side of the kernel choice (docs/architecture.md, "Why numba"; bench/kernel_choice.py runs it).
// The model is built here by hand with Table 1's masses, centres of mass and inertias (three
// revolute joints, z, y, y). Built against the headers of the libpinocchio wheel in .venv and cmeel-eigen
// (pip install cmeel-eigen into a scratch venv, EIGEN below), with g++ 12:
//
//   P=.venv/lib/python3.11/site-packages/cmeel.prefix
//   g++ -O2 -DNDEBUG -std=c++17 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
//       -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
//       -I$P/include -I$EIGEN/include -I$EIGEN/include/eigen3 bench/pinocchio_aba.cpp \
//       -o /tmp/pinocchio_aba -L$P/lib -lpinocchio_default -lboost_serialization \
//       -Wl,-rpath,$P/lib
//
// (2026-12-23: 1 min 39 s wall and 2.7 GB of memory for this one file.)
#include <pinocchio/multibody.hpp>

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <chrono>
#include <cstdio>
using namespace pinocchio;
int main() {
  Model model;
  JointIndex j1 = model.addJoint(0, JointModelRZ(), SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.15)), "j1");
  model.appendBodyToJoint(j1, Inertia(56.5, Eigen::Vector3d(-0.0983, -0.0029, -0.0854), Eigen::Vector3d(0.39, 0.59, 0.56).asDiagonal()));
  JointIndex j2 = model.addJoint(j1, JointModelRY(), SE3::Identity(), "j2");
  model.appendBodyToJoint(j2, Inertia(35.6, Eigen::Vector3d(-0.0055, 1e-6, -0.1569), Eigen::Vector3d(0.76, 0.44, 0.39).asDiagonal()));
  JointIndex j3 = model.addJoint(j2, JointModelRY(), SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, -0.255)), "j3");
  model.appendBodyToJoint(j3, Inertia(58.9, Eigen::Vector3d(0.0546, -1e-5, 0.0805), Eigen::Vector3d(0.22, 1.2, 1.2).asDiagonal()));
  Data data(model);
  Eigen::VectorXd q = Eigen::VectorXd::Constant(3, 0.1), v = q, tau = q;
  auto t0 = std::chrono::steady_clock::now();
  double acc = 0;
  for (int i = 0; i < 1000000; ++i) { q[0] = 1e-7 * i; aba(model, data, q, v, tau); acc += data.ddq[0]; }
  auto t1 = std::chrono::steady_clock::now();
  std::printf("aba ns %.1f (%g)\n", std::chrono::duration<double, std::nano>(t1 - t0).count() / 1e6, acc);
}
