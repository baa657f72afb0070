// Test support: the credit-allocation LP (src/rl/credit/credit.hpp, C1-C2) solved
// directly with GLPK's simplex, the independent reference for the Lagrangian
// decomposition. Used by tests/rl/credit/credit_test.cpp and bench/credit_bench.cpp
// (link GLPK::GLPK). Silent: GLPK's terminal output is switched off.
//
// LP for the alive agents n = 1..N, |.| split with auxiliary variables:
//   min  sum_n u_n + rho sum_n v_n
//   s.t. u_n - r_n >= -c_n,  u_n + r_n >= c_n      (u_n >= |r_n - c_n|)
//        v_n - r_n >= -R_n,  v_n + r_n >= R_n      (v_n >= |r_n - R_n|)
//        sum_n r_n = r_tot,  r free, u, v >= 0.
#pragma once

#include <glpk.h>

#include <cmath>
#include <cstddef>
#include <span>
#include <stdexcept>
#include <vector>

namespace coadm::test_support {

struct CreditLpSolution {
  std::vector<double> reward;  // r_n of the alive agents, in the order given
  double objective = 0.0;      // GLPK's optimal objective value
};

// Objective of C1 at r: sum_n |r_n - c_n| + rho sum_n |r_n - R_n|.
inline double credit_objective(double rho, std::span<const double> c, std::span<const double> local,
                               std::span<const double> r) {
  double f = 0.0;
  for (size_t n = 0; n < r.size(); ++n)
    f += std::abs(r[n] - c[n]) + rho * std::abs(r[n] - local[n]);
  return f;
}

// Solves the LP for one transition (alive agents only, N >= 1). Throws
// std::runtime_error when GLPK does not report an optimum.
inline CreditLpSolution solve_credit_lp_glpk(double rho, std::span<const double> c,
                                             std::span<const double> local, double r_tot) {
  const int n = static_cast<int>(c.size());
  if (n < 1 || local.size() != c.size())
    throw std::runtime_error("solve_credit_lp_glpk: bad sizes");
  glp_term_out(GLP_OFF);
  glp_prob* lp = glp_create_prob();
  glp_set_obj_dir(lp, GLP_MIN);

  // Columns 1..n: r_n (free); n+1..2n: u_n >= 0; 2n+1..3n: v_n >= 0.
  glp_add_cols(lp, 3 * n);
  for (int j = 1; j <= n; ++j) {
    glp_set_col_bnds(lp, j, GLP_FR, 0.0, 0.0);
    glp_set_col_bnds(lp, n + j, GLP_LO, 0.0, 0.0);
    glp_set_col_bnds(lp, 2 * n + j, GLP_LO, 0.0, 0.0);
    glp_set_obj_coef(lp, n + j, 1.0);
    glp_set_obj_coef(lp, 2 * n + j, rho);
  }

  // Rows 4j-3..4j: the four |.| cuts of agent j; row 4n+1: the budget.
  glp_add_rows(lp, 4 * n + 1);
  std::vector<int> ia(1), ja(1);
  std::vector<double> ar(1);
  auto put = [&](int row, int col, double v) {
    ia.push_back(row), ja.push_back(col), ar.push_back(v);
  };
  for (int j = 1; j <= n; ++j) {
    const double cj = c[static_cast<size_t>(j - 1)], rj = local[static_cast<size_t>(j - 1)];
    const int row = 4 * (j - 1);
    glp_set_row_bnds(lp, row + 1, GLP_LO, -cj, 0.0);
    put(row + 1, n + j, 1.0), put(row + 1, j, -1.0);
    glp_set_row_bnds(lp, row + 2, GLP_LO, cj, 0.0);
    put(row + 2, n + j, 1.0), put(row + 2, j, 1.0);
    glp_set_row_bnds(lp, row + 3, GLP_LO, -rj, 0.0);
    put(row + 3, 2 * n + j, 1.0), put(row + 3, j, -1.0);
    glp_set_row_bnds(lp, row + 4, GLP_LO, rj, 0.0);
    put(row + 4, 2 * n + j, 1.0), put(row + 4, j, 1.0);
  }
  glp_set_row_bnds(lp, 4 * n + 1, GLP_FX, r_tot, r_tot);
  for (int j = 1; j <= n; ++j) put(4 * n + 1, j, 1.0);
  glp_load_matrix(lp, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());

  glp_smcp parm;
  glp_init_smcp(&parm);
  parm.msg_lev = GLP_MSG_OFF;
  const int ret = glp_simplex(lp, &parm);
  if (ret != 0 || glp_get_status(lp) != GLP_OPT) {
    glp_delete_prob(lp);
    throw std::runtime_error("solve_credit_lp_glpk: GLPK found no optimum");
  }
  CreditLpSolution s;
  s.objective = glp_get_obj_val(lp);
  s.reward.resize(static_cast<size_t>(n));
  for (int j = 1; j <= n; ++j) s.reward[static_cast<size_t>(j - 1)] = glp_get_col_prim(lp, j);
  glp_delete_prob(lp);
  return s;
}

}  // namespace coadm::test_support
