// The QP solvers measured for the fast path, on the QPs of dump_problems.py: DAQP (the C
// sources of the daqp 0.11.0 sdist; equality reduction automatic, as daqp.solve, or off),
// proxsuite dense (PROXQP, the headers of the pin wheel's cmeel prefix) and eiquadprog-fast
// (Goldfarb-Idnani, the eiquadprog 1.3.2 wheel). Per solver: median and p99 wall time of setup +
// solve, and the largest difference to the Python path's DAQP solution.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <eiquadprog/eiquadprog-fast.hpp>
#include <proxsuite/proxqp/dense/dense.hpp>

#include "daqp_dense.hpp"

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Problem {
  int n, m, ms, mA;
  RowMat H, A;
  VectorXd f, bu, bl, x;
  std::vector<int> sense;
};

std::vector<Problem> load(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<Problem> out;
  int head[4];
  while (in.read(reinterpret_cast<char*>(head), sizeof(head))) {
    Problem p{head[0], head[1], head[2], head[3]};
    auto rd = [&](double* d, size_t k) { in.read(reinterpret_cast<char*>(d), k * 8); };
    p.H.resize(p.n, p.n);
    rd(p.H.data(), p.n * p.n);
    p.f.resize(p.n);
    rd(p.f.data(), p.n);
    p.A.resize(p.mA, p.n);
    rd(p.A.data(), p.mA * p.n);
    p.bu.resize(p.m);
    rd(p.bu.data(), p.m);
    p.bl.resize(p.m);
    rd(p.bl.data(), p.m);
    p.sense.resize(p.m);
    in.read(reinterpret_cast<char*>(p.sense.data()), p.m * 4);
    p.x.resize(p.n);
    rd(p.x.data(), p.n);
    out.push_back(std::move(p));
  }
  return out;
}

using Clock = std::chrono::steady_clock;

struct Report {
  std::vector<double> us;
  double worst = 0.0;
  int failed = 0;
};

void print(const char* set, const char* name, Report& r) {
  std::sort(r.us.begin(), r.us.end());
  const double p50 = r.us[r.us.size() / 2], p99 = r.us[(r.us.size() * 99) / 100];
  std::printf("%-7s %-28s median %8.2f us  p99 %8.2f us  max |x - x_daqp_py| %.2e  failed %d\n",
              set, name, p50, p99, r.worst, r.failed);
}

Report run_daqp(const std::vector<Problem>& ps, int eq_reduction) {
  Report r;
  for (const auto& p0 : ps) {
    Problem p = p0;
    VectorXd x(p.n), lam(p.m);
    const auto t0 = Clock::now();
    const int flag = ambit_fast::daqp_dense(p.n, p.m, p.ms, p.H.data(), p.f.data(), p.A.data(),
                                            p.bu.data(), p.bl.data(), p.sense.data(), x.data(),
                                            lam.data(), eq_reduction);
    r.us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    if (flag < 1) ++r.failed;
    r.worst = std::max(r.worst, (x - p.x).cwiseAbs().maxCoeff());
  }
  return r;
}

// rows of [I; A] with bl == bu are equalities; the others two-sided inequalities
struct Split {
  MatrixXd Aeq, C;
  VectorXd b, l, u, lbox, ubox;
};

Split split(const Problem& p, bool box) {
  std::vector<int> eq, in;
  for (int i = p.ms; i < p.m; ++i) (p.bl[i] == p.bu[i] ? eq : in).push_back(i - p.ms);
  Split s;
  s.Aeq.resize(eq.size(), p.n);
  s.b.resize(eq.size());
  for (size_t k = 0; k < eq.size(); ++k) {
    s.Aeq.row(k) = p.A.row(eq[k]);
    s.b[k] = p.bu[p.ms + eq[k]];
  }
  const int n_box = box ? 0 : p.ms;
  s.C.resize(in.size() + n_box, p.n);
  s.l.resize(in.size() + n_box);
  s.u.resize(in.size() + n_box);
  s.C.setZero();
  for (int i = 0; i < n_box; ++i) {
    s.C(i, i) = 1.0;
    s.l[i] = p.bl[i];
    s.u[i] = p.bu[i];
  }
  for (size_t k = 0; k < in.size(); ++k) {
    s.C.row(n_box + k) = p.A.row(in[k]);
    s.l[n_box + k] = p.bl[p.ms + in[k]];
    s.u[n_box + k] = p.bu[p.ms + in[k]];
  }
  s.lbox = p.bl.head(p.ms);
  s.ubox = p.bu.head(p.ms);
  return s;
}

Report run_proxsuite(const std::vector<Problem>& ps, proxsuite::proxqp::HessianType ht,
                     double eps) {
  Report r;
  for (const auto& p : ps) {
    const Split s = split(p, true);
    const MatrixXd H = p.H;
    proxsuite::proxqp::dense::QP<double> qp(p.n, s.Aeq.rows(), s.C.rows(), true, ht);
    qp.settings.eps_abs = eps;
    qp.settings.eps_rel = 0.0;
    qp.settings.verbose = false;
    const auto t0 = Clock::now();
    qp.init(H, p.f, s.Aeq, s.b, s.C, s.l, s.u, s.lbox, s.ubox);
    qp.solve();
    r.us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    if (qp.results.info.status != proxsuite::proxqp::QPSolverOutput::PROXQP_SOLVED) ++r.failed;
    r.worst = std::max(r.worst, (qp.results.x - p.x).cwiseAbs().maxCoeff());
  }
  return r;
}

Report run_eiquadprog(const std::vector<Problem>& ps) {
  Report r;
  for (const auto& p : ps) {
    const Split s = split(p, false);
    // CI^T x + ci0 >= 0 from l <= C x <= u, dropping the placeholder bounds (|b| >= 1e8)
    // (and rows with l == u as equalities)
    std::vector<std::pair<int, double>> rows;  // (row, sign)
    std::vector<int> fixed;
    for (int i = 0; i < s.C.rows(); ++i) {
      if (s.l[i] == s.u[i]) {
        fixed.push_back(i);
        continue;
      }
      if (std::abs(s.l[i]) < 1e8) rows.push_back({i, 1.0});
      if (std::abs(s.u[i]) < 1e8) rows.push_back({i, -1.0});
    }
    MatrixXd CI(p.n, rows.size());
    VectorXd ci0(rows.size());
    for (size_t k = 0; k < rows.size(); ++k) {
      const auto [i, sg] = rows[k];
      CI.col(k) = sg * s.C.row(i).transpose();
      ci0[k] = sg > 0 ? -s.l[i] : s.u[i];
    }
    MatrixXd CE(p.n, s.Aeq.rows() + fixed.size());
    VectorXd ce0(CE.cols());
    CE.leftCols(s.Aeq.rows()) = s.Aeq.transpose();
    ce0.head(s.Aeq.rows()) = -s.b;
    for (size_t k = 0; k < fixed.size(); ++k) {
      CE.col(s.Aeq.rows() + k) = s.C.row(fixed[k]).transpose();
      ce0[s.Aeq.rows() + k] = -s.l[fixed[k]];
    }
    const MatrixXd H = p.H;
    VectorXd x(p.n);
    eiquadprog::solvers::EiquadprogFast qp;
    const auto t0 = Clock::now();
    qp.reset(p.n, CE.cols(), CI.cols());
    const auto st = qp.solve_quadprog(H, p.f, CE, ce0, CI, ci0, x);
    r.us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    if (st != eiquadprog::solvers::EIQUADPROG_FAST_OPTIMAL) {
      if (r.failed++ == 0) std::printf("eiquadprog status %d (first failure)\n", int(st));
    }
    r.worst = std::max(r.worst, (x - p.x).cwiseAbs().maxCoeff());
  }
  return r;
}

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : ".";
  for (const char* set : {"wbik", "torque"}) {
    const auto ps = load(dir + "/" + set + ".bin");
    const bool torque = std::string(set) == "torque";
    for (int rep = 0; rep < 2; ++rep) {  // the first pass warms the caches
      auto a = run_daqp(ps, 0);
      auto b = run_daqp(ps, -1);
      auto c = run_proxsuite(ps, proxsuite::proxqp::HessianType::Dense, 1e-9);
      auto d = run_proxsuite(ps, torque ? proxsuite::proxqp::HessianType::Diagonal
                                        : proxsuite::proxqp::HessianType::Dense, 1e-12);
      auto e = run_eiquadprog(ps);
      if (rep == 0) continue;
      print(set, "daqp (eq reduction auto)", a);
      print(set, "daqp (eq reduction off)", b);
      print(set, "proxsuite dense eps 1e-9", c);
      print(set, torque ? "proxsuite diag-H eps 1e-12" : "proxsuite dense eps 1e-12", d);
      print(set, "eiquadprog-fast", e);
    }
  }
  return 0;
}
