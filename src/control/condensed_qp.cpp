#include "condensed_qp.hpp"

#include <algorithm>
#include <cmath>

namespace iaplan::control {

// Eigen::Index-typed sizes, so index products are computed in the index type.
constexpr Eigen::Index kInputSize = vehicle::kInputSize;
constexpr Eigen::Index kStateSize = vehicle::kStateSize;

double CondensedQp::objective(const Eigen::VectorXd& z) const {
  const auto u = z.head(n_u);
  const auto s = z.tail(n_s);
  return 0.5 * u.dot(H * u) + f.dot(u) + c0 + rho1 * s.sum() + rho2 * s.squaredNorm();
}

Eigen::VectorXd CondensedQp::gradient(const Eigen::VectorXd& z) const {
  Eigen::VectorXd g(n_z());
  g.head(n_u) = H * z.head(n_u) + f;
  g.tail(n_s) = Eigen::VectorXd::Constant(n_s, rho1) + 2.0 * rho2 * z.tail(n_s);
  return g;
}

Eigen::VectorXd CondensedQp::constraints(const Eigen::VectorXd& z) const {
  const Eigen::VectorXd gu = G * z.head(n_u);
  Eigen::VectorXd g(n_rows());
  for (Eigen::Index i = 0; i < n_s; ++i) {
    g(2 * i) = gu(i) - z(n_u + i);
    g(2 * i + 1) = gu(i) + z(n_u + i);
  }
  return g;
}

void CondensedQp::row_bounds(Eigen::VectorXd& lower, Eigen::VectorXd& upper) const {
  constexpr double kInf = 2e19;  // Ipopt's default nlp_upper_bound_inf is 1e19
  lower.resize(n_rows());
  upper.resize(n_rows());
  for (Eigen::Index i = 0; i < n_s; ++i) {
    lower(2 * i) = -kInf;
    upper(2 * i) = bound(i) - offset(i);
    lower(2 * i + 1) = -bound(i) - offset(i);
    upper(2 * i + 1) = kInf;
  }
}

Eigen::MatrixXd CondensedQp::jacobian() const {
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n_rows(), n_z());
  for (Eigen::Index i = 0; i < n_s; ++i) {
    J.row(2 * i).head(n_u) = G.row(i);
    J.row(2 * i + 1).head(n_u) = G.row(i);
    J(2 * i, n_u + i) = -1.0;
    J(2 * i + 1, n_u + i) = 1.0;
  }
  return J;
}

Eigen::MatrixXd CondensedQp::hessian() const {
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n_z(), n_z());
  h.topLeftCorner(n_u, n_u) = H;
  h.bottomRightCorner(n_s, n_s).diagonal().setConstant(2.0 * rho2);
  return h;
}

CondensedQp select_rows(const CondensedQp& full, const std::vector<int>& rows) {
  CondensedQp r;
  r.horizon = full.horizon;
  r.n_u = full.n_u;
  r.n_s = static_cast<int>(rows.size());
  r.H = full.H;
  r.f = full.f;
  r.c0 = full.c0;
  r.G.resize(r.n_s, full.n_u);
  r.offset.resize(r.n_s);
  r.bound.resize(r.n_s);
  r.row_cols.resize(r.n_s);
  for (int i = 0; i < r.n_s; ++i) {
    r.G.row(i) = full.G.row(rows[i]);
    r.offset(i) = full.offset(rows[i]);
    r.bound(i) = full.bound(rows[i]);
    r.row_cols[i] = full.row_cols[rows[i]];
  }
  r.u_lower = full.u_lower;
  r.u_upper = full.u_upper;
  r.rho1 = full.rho1;
  r.rho2 = full.rho2;
  r.Gamma = full.Gamma;
  r.free_response = full.free_response;
  return r;
}

Eigen::VectorXd soft_constraint_values(const CondensedQp& qp, const Eigen::VectorXd& u) { return qp.G * u + qp.offset; }

CondensedQp build_condensed_qp(const vehicle::State& state, const Eigen::MatrixXd& reference, const MpcConfig& cfg,
                               const vehicle::VehicleParams& p) {
  const int n = cfg.horizon_steps;
  CondensedQp qp;
  qp.horizon = n;
  qp.n_u = kInputSize * n;
  qp.n_s = kSoftPerStage * n;
  qp.rho1 = cfg.slack_weight_linear;
  qp.rho2 = cfg.slack_weight_quadratic;

  // Model linearised about the current state (the paper's "linearised about the current vx").
  const vehicle::AffineModel model =
      vehicle::discretize_zoh(vehicle::linearize(state, vehicle::Input{}, p), cfg.step_s);
  const vehicle::StateVector x0 = vehicle::to_vector(state);

  // Prediction matrices: ξ_{k+1} = A ξ_k + B u_k + c.
  qp.Gamma = Eigen::MatrixXd::Zero(kStateSize * n, qp.n_u);
  qp.free_response.resize(kStateSize * n);
  Eigen::Matrix<double, kStateSize, 1> xf = x0;
  // AB[j] = A^j B
  std::vector<Eigen::Matrix<double, kStateSize, kInputSize>> ab(n);
  ab[0] = model.B;
  for (int j = 1; j < n; ++j) {
    ab[j] = model.A * ab[j - 1];
  }
  for (int k = 0; k < n; ++k) {
    xf = model.A * xf + model.c;
    qp.free_response.segment<kStateSize>(kStateSize * k) = xf;
    for (int j = 0; j <= k; ++j) {
      qp.Gamma.block<kStateSize, kInputSize>(kStateSize * k, kInputSize * j) = ab[k - j];
    }
  }

  // Tracking cost Σ ‖C ξ_k − r_k‖²_Q + ‖u_{k−1}‖²_R with C picking [vx, x, y] (Eq. 19a).
  const int idx[3] = {2, 0, 1};
  const double q[3] = {cfg.weight_vx, cfg.weight_x, cfg.weight_y};
  qp.H = Eigen::MatrixXd::Zero(qp.n_u, qp.n_u);
  qp.f = Eigen::VectorXd::Zero(qp.n_u);
  qp.c0 = 0.0;
  for (int k = 0; k < n; ++k) {
    for (int o = 0; o < 3; ++o) {
      const int row = kStateSize * k + idx[o];
      const auto g = qp.Gamma.row(row).head(kInputSize * (k + 1));
      const double e0 = qp.free_response(row) - reference(k, o);
      qp.H.topLeftCorner(kInputSize * (k + 1), kInputSize * (k + 1)).noalias() += 2.0 * q[o] * g.transpose() * g;
      qp.f.head(kInputSize * (k + 1)) += 2.0 * q[o] * e0 * g.transpose();
      qp.c0 += q[o] * e0 * e0;
    }
    qp.H(kInputSize * k, kInputSize * k) += 2.0 * cfg.weight_ax;
    qp.H(kInputSize * k + 1, kInputSize * k + 1) += 2.0 * cfg.weight_steer;
  }

  // Soft constraints (Eqs. 19c–e), linear in the states with vx frozen at the linearisation speed.
  const double v = std::max(state.vx_mps, 1.0);
  const double lf = p.cg_to_front_m;
  const double lr = p.cg_to_rear_m;
  const double alpha_f_max = vehicle::front_slip_limit_rad(p);
  const double alpha_r_max = vehicle::rear_slip_limit_rad(p);
  const double gamma_max = vehicle::yaw_rate_limit_radps(v, p);
  qp.G = Eigen::MatrixXd::Zero(qp.n_s, qp.n_u);
  qp.offset.resize(qp.n_s);
  qp.bound.resize(qp.n_s);
  qp.row_cols.resize(qp.n_s);
  for (int k = 0; k < n; ++k) {
    const int r = kSoftPerStage * k;
    // α_f,k = δ_k − (vy_k + l_f γ_k)/v with ξ_0 the measured state.
    Eigen::RowVectorXd gf = Eigen::RowVectorXd::Zero(qp.n_u);
    double of = 0.0;
    if (k == 0) {
      of = -(x0(3) + lf * x0(5)) / v;
    } else {
      const int base = kStateSize * (k - 1);
      gf = -(qp.Gamma.row(base + 3) + lf * qp.Gamma.row(base + 5)) / v;
      of = -(qp.free_response(base + 3) + lf * qp.free_response(base + 5)) / v;
    }
    gf(kInputSize * k + 1) += 1.0;
    qp.G.row(r) = gf;
    qp.offset(r) = of;
    qp.bound(r) = alpha_f_max;
    qp.row_cols[r] = kInputSize * (k + 1);
    // γ_{k+1}.
    const int base = kStateSize * k;
    qp.G.row(r + 1) = qp.Gamma.row(base + 5);
    qp.offset(r + 1) = qp.free_response(base + 5);
    qp.bound(r + 1) = gamma_max;
    qp.row_cols[r + 1] = kInputSize * (k + 1);
    // α_r,k+1 = −(vy − l_r γ)/v.
    qp.G.row(r + 2) = -(qp.Gamma.row(base + 3) - lr * qp.Gamma.row(base + 5)) / v;
    qp.offset(r + 2) = -(qp.free_response(base + 3) - lr * qp.free_response(base + 5)) / v;
    qp.bound(r + 2) = alpha_r_max;
    qp.row_cols[r + 2] = kInputSize * (k + 1);
  }

  qp.u_lower.resize(qp.n_u);
  qp.u_upper.resize(qp.n_u);
  for (int k = 0; k < n; ++k) {
    qp.u_lower(kInputSize * k) = p.min_accel_mps2;
    qp.u_upper(kInputSize * k) = p.max_accel_mps2;
    qp.u_lower(kInputSize * k + 1) = -p.max_steer_rad;
    qp.u_upper(kInputSize * k + 1) = p.max_steer_rad;
  }
  return qp;
}

}  // namespace iaplan::control
