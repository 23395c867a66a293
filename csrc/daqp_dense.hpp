// A thin call into DAQP's C API (the same sources and defaults as the `daqp` Python package).
#pragma once

namespace ambit_fast {

/// Solve ``min 0.5 x'Hx + f'x  s.t.  blower <= [x_bounds; A x] <= bupper`` with DAQP's default
/// settings (as ``daqp.solve`` passes them). H (n, n) and A (m - ms, n) are row-major; the
/// first ``ms`` constraints are simple bounds. sense (m,) is read and written like the Python
/// wrapper's. ``eq_reduction``: DAQP's setting (0 automatic, the default; -1 off: the
/// equalities stay constraints of the dual active set). Returns the exit flag; x (n,) and
/// lam (m,) are written.
int daqp_dense(int n, int m, int ms, double* H, double* f, double* A, double* bupper,
               double* blower, int* sense, double* x, double* lam, int eq_reduction = 0);

}  // namespace ambit_fast
