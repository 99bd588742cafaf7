// Pinocchio's generated code (its CppADCodeGen path, as pinocchio/codegen/code-generator-algo.hpp builds
// it: the algorithm taped on CppAD::AD<CppAD::cg::CG<double>>, ADFun::optimize("no_compare_op"), C
// source by ModelCSourceGen, compiled into a shared library by DynamicModelLibraryProcessor with gcc),
// timed over the states of bench/c/states.h (bench/pinocchio_codegen.py).
//
//   ./pinocchio_codegen CALLS REPEATS LIBDIR FLAGS
//
// Functions (inputs -> outputs), as rrarm's generated ones compute them for the benchmark's loop:
//   H: crba(q), the upper triangle (n (n + 1) / 2 entries: Pinocchio's CodeGenCRBA)
//   forward_dynamics: aba(q, v, tau - D v)        inverse_dynamics: rnea(q, v, a) + D v
//   Y: computeJointTorqueRegressor(q, v, a), n x 10 n
// The robot comes from model.h and pin_model.h (the same model as the other C++ loops).  The library
// LIBDIR/cg_dynamics.so is generated on the first run (taping, C generation, gcc with FLAGS: its
// seconds printed on stderr as "codegen_s SECONDS") and loaded by the later ones; then per function
// "NAME NS_PER_CALL CHECKSUM" on stdout, as bench/c/timing.h prints it.
#include <pinocchio/codegen/cppadcg.hpp>   // before any other Pinocchio header
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/regressor.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <chrono>
#include <memory>
#include <sstream>
#include <string>
#include <vector>
#include "states.h"
#include "timing.h"
#include "model.h"
#include "pin_model.h"

using Scalar = double;
using CGScalar = CppAD::cg::CG<Scalar>;
using ADScalar = CppAD::AD<CGScalar>;
using ADModel = pinocchio::ModelTpl<ADScalar>;
using ADData = pinocchio::DataTpl<ADScalar>;
using ADVector = Eigen::Matrix<ADScalar, Eigen::Dynamic, 1>;

// One taped function: X (its inputs) -> Y, recorded by `body`, then optimized as Pinocchio does.
template <typename Body>
static std::unique_ptr<CppAD::ADFun<CGScalar>> tape(int n_in, Body body) {
  ADVector X = ADVector::Zero(n_in);
  CppAD::Independent(X);
  ADVector Y = body(X);
  auto fun = std::make_unique<CppAD::ADFun<CGScalar>>(X, Y);
  fun->optimize("no_compare_op");
  return fun;
}

int main(int argc, char** argv) {
  if (argc < 5) { std::fprintf(stderr, "usage: %s CALLS REPEATS LIBDIR FLAGS\n", argv[0]); return 2; }
  long calls = std::atol(argv[1]);
  int repeats = std::atoi(argv[2]);
  std::string libdir = argv[3], flags = argv[4];
  make_states();
  pinocchio::Model model = make_model();
  ADModel ad_model = model.cast<ADScalar>();
  ADData ad_data(ad_model);
  const int n = NDOF;
  Eigen::VectorXd damping = DAMPING;
  ADVector ad_damping = damping.cast<ADScalar>();

  const char* names[] = {"H", "forward_dynamics", "inverse_dynamics", "Y"};
  std::unique_ptr<CppAD::cg::DynamicLib<Scalar>> lib;
  std::string path = libdir + "/cg_dynamics" + CppAD::cg::system::SystemInfo<>::DYNAMIC_LIB_EXTENSION;
  if (std::FILE* f = std::fopen(path.c_str(), "rb")) {
    std::fclose(f);
    lib.reset(new CppAD::cg::LinuxDynamicLib<Scalar>(path));
  } else {
  auto t0 = std::chrono::steady_clock::now();
  std::vector<std::unique_ptr<CppAD::ADFun<CGScalar>>> funs;
  funs.push_back(tape(n, [&](const ADVector& X) {
    pinocchio::crba(ad_model, ad_data, X);
    ADVector Y(n * (n + 1) / 2);
    int k = 0;
    for (int i = 0; i < n; ++i)
      for (int j = i; j < n; ++j) Y[k++] = ad_data.M(i, j);
    return Y;
  }));
  funs.push_back(tape(3 * n, [&](const ADVector& X) {
    ADVector tau = X.segment(2 * n, n) - ad_damping.cwiseProduct(X.segment(n, n));
    pinocchio::aba(ad_model, ad_data, X.head(n), X.segment(n, n), tau, pinocchio::Convention::WORLD);
    return ADVector(ad_data.ddq);
  }));
  funs.push_back(tape(3 * n, [&](const ADVector& X) {
    pinocchio::rnea(ad_model, ad_data, X.head(n), X.segment(n, n), X.segment(2 * n, n));
    return ADVector(ad_data.tau + ad_damping.cwiseProduct(X.segment(n, n)));
  }));
  funs.push_back(tape(3 * n, [&](const ADVector& X) {
    pinocchio::computeJointTorqueRegressor(ad_model, ad_data, X.head(n), X.segment(n, n), X.segment(2 * n, n));
    ADVector Y(n * 10 * n);
    for (int c = 0; c < 10 * n; ++c)
      for (int r = 0; r < n; ++r) Y[c * n + r] = ad_data.jointTorqueRegressor(r, c);   // column-major, as CasADi's
    return Y;
  }));
  std::vector<std::unique_ptr<CppAD::cg::ModelCSourceGen<Scalar>>> sources;
  for (size_t i = 0; i < funs.size(); ++i) {
    sources.push_back(std::make_unique<CppAD::cg::ModelCSourceGen<Scalar>>(*funs[i], names[i]));
    sources.back()->setCreateForwardZero(true);
  }
  CppAD::cg::ModelLibraryCSourceGen<Scalar> library(*sources[0], *sources[1], *sources[2], *sources[3]);
  CppAD::cg::DynamicModelLibraryProcessor<Scalar> processor(library, libdir + "/cg_dynamics");
  CppAD::cg::GccCompiler<Scalar> compiler("/usr/bin/gcc");
  std::vector<std::string> compile_flags = compiler.getCompileFlags();
  compile_flags[0] = flags;                  // Pinocchio's CodeGenBase::compileLib sets its -Ofast here
  compiler.setCompileFlags(compile_flags);
  compiler.setTemporaryFolder(libdir + "/tmp");
  lib = processor.createDynamicLibrary(compiler);
  double codegen_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "codegen_s %.3f\n", codegen_s);
  }

  std::vector<std::unique_ptr<CppAD::cg::GenericModel<Scalar>>> models;
  for (const char* name : names) models.push_back(lib->model(name));
  std::vector<double> x(3 * n), y(n * 10 * n);
  auto eval = [&](int which, const state_t* st, int n_in, int n_out) {
    CppAD::cg::ArrayView<const Scalar> xv(x.data(), (size_t)n_in);
    CppAD::cg::ArrayView<Scalar> yv(y.data(), (size_t)n_out);
    models[which]->ForwardZero(xv, yv);
    double s = 0.0;
    for (int i = 0; i < n_out; ++i) s += y[i];
    (void)st;
    return s;
  };
#define FILL(a, b, c)                                            \
  for (int i = 0; i < n; ++i) { x[i] = a[i]; x[n + i] = b[i]; x[2 * n + i] = c[i]; }
  TIME_LOOP("H", { for (int i = 0; i < n; ++i) x[i] = st->q[i]; sum += eval(0, st, n, n * (n + 1) / 2); });
  TIME_LOOP("forward_dynamics", { FILL(st->q, st->qd, st->u); sum += eval(1, st, 3 * n, n); });
  TIME_LOOP("inverse_dynamics", { FILL(st->q, st->qd, st->a); sum += eval(2, st, 3 * n, n); });
  TIME_LOOP("Y", { FILL(st->q, st->qd, st->a); sum += eval(3, st, 3 * n, n * 10 * n); });
  return 0;
}
