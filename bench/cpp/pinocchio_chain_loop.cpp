// The n-joint planar chain of bench/robots.py in Pinocchio's C++ API, timed like
// bench/c/chain_loop.c: NDOF revolute-Z joints, joint i+1 at (L_i, 0, 0) of joint i, link i with
// mass m_i, centre of mass (lc_i, 0, 0) and rotational inertia I_i about z, gravity (0, -g, 0).
// Parameters from the command line (bench/c/chain_loop_common.h), linked against
// libpinocchio_default as bench/cpp/pinocchio_loop.cpp is.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include "chain_loop_common.h"

int main(int argc, char** argv) {
  using namespace pinocchio;
  long calls;
  int repeats;
  parse_args(argc, argv, &calls, &repeats);
  make_states();
  const double* m = P; const double* L = P + NDOF; const double* lc = P + 2 * NDOF; const double* I = P + 3 * NDOF;
  const double g = P[4 * NDOF];
  Model model;
  JointIndex parent = 0;
  Eigen::Vector3d at(0, 0, 0);
  for (int i = 0; i < NDOF; ++i) {
    JointIndex j = model.addJoint(parent, JointModelRZ(), SE3(Eigen::Matrix3d::Identity(), at), "j" + std::to_string(i));
    model.appendBodyToJoint(j, Inertia(m[i], Eigen::Vector3d(lc[i], 0, 0),
                                       Eigen::Vector3d(0, I[i], I[i]).asDiagonal().toDenseMatrix()), SE3::Identity());
    parent = j;
    at = Eigen::Vector3d(L[i], 0, 0);
  }
  model.gravity.linear(Eigen::Vector3d(0, -g, 0));
  Data data(model);
  typedef Eigen::Map<const Eigen::VectorXd> Map;
  typedef Eigen::Ref<const Eigen::VectorXd> Vec;
#define Q Vec(Map(st->q, NDOF))
#define QD Vec(Map(st->qd, NDOF))
#define U Vec(Map(st->u, NDOF))
#define A Vec(Map(st->a, NDOF))
  TIME_LOOP("H", {
    crba(model, data, Q);
    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
    sum += data.M.sum();
  });
  TIME_LOOP("Y", {
    computeJointTorqueRegressor(model, data, Q, QD, A);
    sum += data.jointTorqueRegressor.sum();
  });
  TIME_LOOP("forward_dynamics", {
    aba(model, data, Q, QD, U);
    sum += data.ddq.sum();
  });
  TIME_LOOP("inverse_dynamics", {
    rnea(model, data, Q, QD, A);
    sum += data.tau.sum();
  });
  return 0;
}
