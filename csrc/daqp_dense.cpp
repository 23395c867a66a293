#include "daqp_dense.hpp"

extern "C" {
#include "api.h"
}

namespace ambit_fast {

int daqp_dense(int n, int m, int ms, double* H, double* f, double* A, double* bupper,
               double* blower, int* sense, double* x, double* lam, int eq_reduction) {
  DAQPProblem qp = {n, m, ms, H, f, A, bupper, blower, sense, nullptr, 0, 0};
  DAQPSettings settings;
  daqp_default_settings(&settings);
  settings.eq_reduction = eq_reduction;
  DAQPResult res = {x, lam, 0.0, 0.0, 0, 0, 0, 0.0, 0.0};
  daqp_quadprog(&res, &qp, &settings);
  return res.exitflag;
}

}  // namespace ambit_fast
