#include "dense_qp_solver.hpp"

#include <Eigen/Cholesky>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace iaplan::control {
namespace {

// The inequality rows of the interior point, for p soft constraints and n inputs, in this order:
//   U_j: g_j u − s_j ≤ b_j − o_j      L_j: −g_j u − s_j ≤ b_j + o_j      S_j: −s_j ≤ 0
//   H_k: u_k ≤ upper_k                 O_k: −u_k ≤ −lower_k
// Each has a slack w ≥ 0 (w = c0 − a·z at a primal-feasible point) and a multiplier λ ≥ 0.
struct Layout {
  int n = 0;  // inputs
  int p = 0;  // soft constraints
  int m() const { return 3 * p + 2 * n; }
  int upper(int j) const { return j; }
  int lower(int j) const { return p + j; }
  int slack(int j) const { return 2 * p + j; }
  int box_upper(int k) const { return 3 * p + k; }
  int box_lower(int k) const { return 3 * p + n + k; }
};

// The soft constraints of the solve, copied out of the QP: g_j's non-zero head and the row's constants.
struct SoftRows {
  std::vector<Eigen::RowVectorXd> g;  // g_j restricted to its first cols[j] columns
  std::vector<int> cols;
  Eigen::VectorXd offset;
  Eigen::VectorXd bound;
};

SoftRows soft_rows(const CondensedQp& qp, const std::vector<int>& rows) {
  SoftRows out;
  const auto p = static_cast<Eigen::Index>(rows.size());
  out.offset.resize(p);
  out.bound.resize(p);
  for (Eigen::Index j = 0; j < p; ++j) {
    const int i = rows[static_cast<std::size_t>(j)];
    const int c = std::max(1, std::min(qp.row_cols[static_cast<std::size_t>(i)], qp.n_u));
    out.cols.push_back(c);
    out.g.emplace_back(qp.G.row(i).head(c));
    out.offset(j) = qp.offset(i);
    out.bound(j) = qp.bound(i);
  }
  return out;
}

double row_value(const SoftRows& rows, int j, const Eigen::VectorXd& u) {
  return rows.g[static_cast<std::size_t>(j)].dot(u.head(rows.cols[static_cast<std::size_t>(j)]));
}

// The interior-point iterate and the problem constants it works on.
class InteriorPoint {
 public:
  InteriorPoint(const CondensedQp& qp, const SoftRows& rows) : qp_(qp), rows_(rows) {
    lay_.n = qp.n_u;
    lay_.p = static_cast<int>(rows.g.size());
    c0_.resize(lay_.m());
    for (int j = 0; j < lay_.p; ++j) {
      c0_(lay_.upper(j)) = rows.bound(j) - rows.offset(j);
      c0_(lay_.lower(j)) = rows.bound(j) + rows.offset(j);
      c0_(lay_.slack(j)) = 0.0;
    }
    for (int k = 0; k < lay_.n; ++k) {
      c0_(lay_.box_upper(k)) = qp.u_upper(k);
      c0_(lay_.box_lower(k)) = -qp.u_lower(k);
    }
    scale_d_ = std::max({1.0, qp.f.cwiseAbs().maxCoeff(), qp.rho1});
    scale_p_ = std::max(1.0, c0_.cwiseAbs().maxCoeff());
  }

  // A primal-feasible, well-centred start: u strictly inside the box, slacks that put every soft row strictly
  // inside its band, multipliers λ = μ0 / w.
  void start(const Eigen::VectorXd& u_start) {
    u_ = u_start;
    for (int k = 0; k < lay_.n; ++k) {
      const double margin = 0.01 * (qp_.u_upper(k) - qp_.u_lower(k));
      u_(k) = std::clamp(u_(k), qp_.u_lower(k) + margin, qp_.u_upper(k) - margin);
    }
    s_.resize(lay_.p);
    for (int j = 0; j < lay_.p; ++j) {
      const double v = row_value(rows_, j, u_) + rows_.offset(j);
      s_(j) = std::max(std::abs(v) - rows_.bound(j), 0.0) + 0.1 * rows_.bound(j);
    }
    w_ = c0_ - a_times(u_, s_);
    constexpr double kMu0 = 1.0;
    lambda_ = (kMu0 / w_.array()).matrix();
  }

  // One Mehrotra predictor-corrector step. False when the Newton matrix cannot be factorised.
  bool step() {
    const Eigen::VectorXd rd = dual_residual();
    const Eigen::VectorXd rp = a_times(u_, s_) + w_ - c0_;
    const int m = lay_.m();
    if (!factorise()) {
      return false;
    }
    // Predictor (affine scaling): r_c = w∘λ.
    Eigen::VectorXd rc = w_.cwiseProduct(lambda_);
    Eigen::VectorXd du, ds, dw, dl;
    direction(rd, rp, rc, du, ds, dw, dl);
    const double alpha_aff = max_step(dw, dl, 1.0);
    const double mu = w_.dot(lambda_) / m;
    const double mu_aff = (w_ + alpha_aff * dw).dot(lambda_ + alpha_aff * dl) / m;
    const double sigma = std::pow(std::clamp(mu_aff / mu, 0.0, 1.0), 3);
    // Corrector: r_c = w∘λ + Δw_aff∘Δλ_aff − σμ.
    rc += dw.cwiseProduct(dl) - Eigen::VectorXd::Constant(m, sigma * mu);
    direction(rd, rp, rc, du, ds, dw, dl);
    const double alpha = max_step(dw, dl, 0.99);
    u_ += alpha * du;
    s_ += alpha * ds;
    w_ += alpha * dw;
    lambda_ += alpha * dl;
    return u_.allFinite() && s_.allFinite() && w_.allFinite() && lambda_.allFinite();
  }

  bool converged(double tolerance) const {
    const double rd = dual_residual().cwiseAbs().maxCoeff();
    const double rp = (a_times(u_, s_) + w_ - c0_).cwiseAbs().maxCoeff();
    // The duality gap wᵀλ bounds the objective's distance to the optimum.
    const double gap = w_.dot(lambda_);
    const double f =
        0.5 * u_.dot(qp_.H * u_) + qp_.f.dot(u_) + qp_.c0 + qp_.rho1 * s_.sum() + qp_.rho2 * s_.squaredNorm();
    return rd <= tolerance * scale_d_ && rp <= tolerance * scale_p_ && gap <= tolerance * std::max(1.0, std::abs(f));
  }

  const Eigen::VectorXd& u() const { return u_; }
  const Eigen::VectorXd& s() const { return s_; }

 private:
  // A z for z = (u, s).
  Eigen::VectorXd a_times(const Eigen::VectorXd& u, const Eigen::VectorXd& s) const {
    Eigen::VectorXd out(lay_.m());
    for (int j = 0; j < lay_.p; ++j) {
      const double gu = row_value(rows_, j, u);
      out(lay_.upper(j)) = gu - s(j);
      out(lay_.lower(j)) = -gu - s(j);
      out(lay_.slack(j)) = -s(j);
    }
    out.segment(lay_.box_upper(0), lay_.n) = u;
    out.segment(lay_.box_lower(0), lay_.n) = -u;
    return out;
  }

  // r_d = P z + q + Aᵀλ, stacked (u part, s part).
  Eigen::VectorXd dual_residual() const {
    Eigen::VectorXd r(lay_.n + lay_.p);
    r.head(lay_.n) =
        qp_.H * u_ + qp_.f + lambda_.segment(lay_.box_upper(0), lay_.n) - lambda_.segment(lay_.box_lower(0), lay_.n);
    for (int j = 0; j < lay_.p; ++j) {
      const std::size_t jj = static_cast<std::size_t>(j);
      r.head(rows_.cols[jj]) += (lambda_(lay_.upper(j)) - lambda_(lay_.lower(j))) * rows_.g[jj].transpose();
      r(lay_.n + j) =
          qp_.rho1 + 2.0 * qp_.rho2 * s_(j) - lambda_(lay_.upper(j)) - lambda_(lay_.lower(j)) - lambda_(lay_.slack(j));
    }
    return r;
  }

  // The reduced Newton matrix H + Σ_j c_j g_jᵀg_j + diag(d_box) with d = λ/w, factorised.
  bool factorise() {
    d_ = lambda_.cwiseQuotient(w_);
    m_ = qp_.H;
    m_.diagonal() += d_.segment(lay_.box_upper(0), lay_.n) + d_.segment(lay_.box_lower(0), lay_.n);
    e_.resize(lay_.p);
    big_e_.resize(lay_.p);
    for (int j = 0; j < lay_.p; ++j) {
      const double du = d_(lay_.upper(j));
      const double dl = d_(lay_.lower(j));
      e_(j) = dl - du;
      big_e_(j) = 2.0 * qp_.rho2 + du + dl + d_(lay_.slack(j));
      const double c = du + dl - e_(j) * e_(j) / big_e_(j);
      const std::size_t jj = static_cast<std::size_t>(j);
      const int cols = rows_.cols[jj];
      m_.topLeftCorner(cols, cols).selfadjointView<Eigen::Lower>().rankUpdate(rows_.g[jj].transpose(), c);
    }
    llt_.compute(m_);
    return llt_.info() == Eigen::Success;
  }

  // The Newton direction for residuals (r_d, r_p, r_c) with the factorised matrix.
  void direction(const Eigen::VectorXd& rd, const Eigen::VectorXd& rp, const Eigen::VectorXd& rc, Eigen::VectorXd& du,
                 Eigen::VectorXd& ds, Eigen::VectorXd& dw, Eigen::VectorXd& dl) const {
    // v = W⁻¹(r_c − Λ r_p); right-hand side −r_d + Aᵀv, then the slacks eliminated.
    const Eigen::VectorXd v = (rc - lambda_.cwiseProduct(rp)).cwiseQuotient(w_);
    Eigen::VectorXd rhs_u =
        -rd.head(lay_.n) + v.segment(lay_.box_upper(0), lay_.n) - v.segment(lay_.box_lower(0), lay_.n);
    Eigen::VectorXd rhs_s(lay_.p);
    for (int j = 0; j < lay_.p; ++j) {
      const std::size_t jj = static_cast<std::size_t>(j);
      rhs_u.head(rows_.cols[jj]) += (v(lay_.upper(j)) - v(lay_.lower(j))) * rows_.g[jj].transpose();
      rhs_s(j) = -rd(lay_.n + j) - v(lay_.upper(j)) - v(lay_.lower(j)) - v(lay_.slack(j));
      rhs_u.head(rows_.cols[jj]) -= (e_(j) * rhs_s(j) / big_e_(j)) * rows_.g[jj].transpose();
    }
    du = llt_.solve(rhs_u);
    ds.resize(lay_.p);
    for (int j = 0; j < lay_.p; ++j) {
      ds(j) = (rhs_s(j) - e_(j) * row_value(rows_, j, du)) / big_e_(j);
    }
    // Δw = −r_p − AΔz, Δλ = W⁻¹(−r_c − Λ Δw).
    dw = -rp - a_times(du, ds);
    dl = (-rc - lambda_.cwiseProduct(dw)).cwiseQuotient(w_);
  }

  // The largest step in (0, 1] keeping w and λ positive, times `fraction` of the way to the boundary.
  double max_step(const Eigen::VectorXd& dw, const Eigen::VectorXd& dl, double fraction) const {
    double alpha = 1.0 / fraction;
    for (int r = 0; r < lay_.m(); ++r) {
      if (dw(r) < 0.0) alpha = std::min(alpha, -w_(r) / dw(r));
      if (dl(r) < 0.0) alpha = std::min(alpha, -lambda_(r) / dl(r));
    }
    return std::min(1.0, fraction * alpha);
  }

  const CondensedQp& qp_;
  const SoftRows& rows_;
  Layout lay_;
  Eigen::VectorXd c0_;
  double scale_d_ = 1.0;
  double scale_p_ = 1.0;
  Eigen::VectorXd u_, s_, w_, lambda_;
  // Per-iteration factorisation data.
  Eigen::VectorXd d_, e_, big_e_;
  Eigen::MatrixXd m_;
  Eigen::LLT<Eigen::MatrixXd, Eigen::Lower> llt_;
};

bool inside_box(const CondensedQp& qp, const Eigen::VectorXd& u) {
  for (int k = 0; k < qp.n_u; ++k) {
    if (u(k) < qp.u_lower(k) || u(k) > qp.u_upper(k)) {
      return false;
    }
  }
  return true;
}

double objective(const CondensedQp& qp, const Eigen::VectorXd& u, const Eigen::VectorXd& s) {
  return 0.5 * u.dot(qp.H * u) + qp.f.dot(u) + qp.c0 + qp.rho1 * s.sum() + qp.rho2 * s.squaredNorm();
}

// |g_i u + o_i| / b_i of every soft constraint.
Eigen::VectorXd levels(const CondensedQp& qp, const Eigen::VectorXd& u) {
  return soft_constraint_values(qp, u).cwiseAbs().cwiseQuotient(qp.bound);
}

}  // namespace

DenseQpResult solve_qp_dense(const CondensedQp& qp, const Eigen::VectorXd& u_start_in, const std::vector<char>& hint,
                             const DenseQpOptions& options) {
  using Clock = std::chrono::steady_clock;
  const bool timed = options.deadline_s > 0.0;
  const Clock::time_point t0 = timed ? Clock::now() : Clock::time_point{};
  const Eigen::VectorXd u_start = u_start_in.size() == qp.n_u ? u_start_in : Eigen::VectorXd::Zero(qp.n_u);
  DenseQpResult out;
  out.slacks = Eigen::VectorXd::Zero(qp.n_s);
  out.included.assign(static_cast<std::size_t>(qp.n_s), 0);
  // 1. The unconstrained minimiser, when it satisfies every constraint.
  const Eigen::LLT<Eigen::MatrixXd> llt_h(qp.H);
  Eigen::VectorXd u_free = Eigen::VectorXd::Zero(qp.n_u);
  if (llt_h.info() == Eigen::Success) {
    u_free = llt_h.solve(-qp.f);
    const Eigen::VectorXd level = levels(qp, u_free);
    if (u_free.allFinite() && inside_box(qp, u_free) && (qp.n_s == 0 || level.maxCoeff() <= 1.0)) {
      out.u = u_free;
      out.objective = objective(qp, out.u, out.slacks);
      return out;
    }
  }
  // 2. Screening: the constraints near their bounds at u*, at the start, or hinted.
  {
    const Eigen::VectorXd at_free = u_free.allFinite() ? levels(qp, u_free) : Eigen::VectorXd::Ones(qp.n_s);
    const Eigen::VectorXd at_start = levels(qp, u_start);
    for (int i = 0; i < qp.n_s; ++i) {
      const bool hinted = static_cast<int>(hint.size()) == qp.n_s && hint[static_cast<std::size_t>(i)] != 0;
      out.included[static_cast<std::size_t>(i)] =
          hinted || at_free(i) >= options.screening_fraction || at_start(i) >= options.screening_fraction;
    }
  }
  // 3. Interior point on the included constraints; add the left-out ones the solution violates, again.
  out.status = DenseQpStatus::kMaxIterations;
  Eigen::VectorXd u = u_start;
  for (;;) {
    std::vector<int> rows;
    for (int i = 0; i < qp.n_s; ++i) {
      if (out.included[static_cast<std::size_t>(i)] != 0) rows.push_back(i);
    }
    const SoftRows soft = soft_rows(qp, rows);
    InteriorPoint ipm(qp, soft);
    ipm.start(u_start);
    ++out.rounds;
    bool solved = false;
    while (out.iterations < options.max_iterations) {
      if (!ipm.step()) {
        out.status = DenseQpStatus::kNumericalError;
        break;
      }
      ++out.iterations;
      if (ipm.converged(options.tolerance)) {
        solved = true;
        break;
      }
      if (timed && std::chrono::duration<double>(Clock::now() - t0).count() >= options.deadline_s) {
        out.status = DenseQpStatus::kDeadline;
        break;
      }
    }
    u = ipm.u();
    out.slacks.setZero();
    for (std::size_t j = 0; j < rows.size(); ++j) {
      out.slacks(rows[j]) = ipm.s()(static_cast<Eigen::Index>(j));
    }
    const Eigen::VectorXd level = levels(qp, u);
    int violated = 0;
    for (int i = 0; i < qp.n_s; ++i) {
      if (out.included[static_cast<std::size_t>(i)] == 0 && level(i) > 1.0) {
        ++violated;
      }
    }
    if (!solved || violated == 0) {
      out.status = solved ? DenseQpStatus::kSolved : out.status;
      out.unchecked_violations = violated;
      break;
    }
    for (int i = 0; i < qp.n_s; ++i) {
      out.included[static_cast<std::size_t>(i)] |= static_cast<char>(level(i) >= options.screening_fraction);
    }
  }
  out.u = u;
  out.objective = objective(qp, out.u, out.slacks);
  return out;
}

}  // namespace iaplan::control
