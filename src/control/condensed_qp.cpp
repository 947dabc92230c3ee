#include "condensed_qp.hpp"

#include <algorithm>
#include <cassert>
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

namespace {

constexpr double kPi = 3.14159265358979323846;

// The angle a wrapped into [−π, π].
double wrap_angle(double a) { return std::remainder(a, 2.0 * kPi); }

bool finite_sample(const ReferenceSample& r) {
  return std::isfinite(r.t_s) && std::isfinite(r.x_m) && std::isfinite(r.y_m) && std::isfinite(r.speed_mps);
}

// Each sample's heading: its own, or the direction from the previous to the next sample; unwrapped so that
// the sequence runs continuously from yaw_now.
std::vector<double> sample_headings(const std::vector<ReferenceSample>& ref, double yaw_now) {
  constexpr double kStandingSq_m2 = 1e-6;  // samples closer than 1 mm give no direction
  const std::size_t m = ref.size();
  std::vector<double> heading(m);
  double last = yaw_now;
  for (std::size_t i = 0; i < m; ++i) {
    double h = ref[i].heading_rad;
    if (!std::isfinite(h)) {
      const ReferenceSample& a = ref[i == 0 ? 0 : i - 1];
      const ReferenceSample& b = ref[i + 1 == m ? i : i + 1];
      const double dx = b.x_m - a.x_m;
      const double dy = b.y_m - a.y_m;
      h = dx * dx + dy * dy > kStandingSq_m2 ? std::atan2(dy, dx) : last;
    }
    heading[i] = last + wrap_angle(h - last);
    last = heading[i];
  }
  return heading;
}

}  // namespace

bool sample_reference(const std::vector<ReferenceSample>& ref, int n, double dt, double yaw_now_rad,
                      Eigen::MatrixXd& out) {
  if (ref.size() < 2) {
    return false;
  }
  for (std::size_t i = 0; i < ref.size(); ++i) {
    if (!finite_sample(ref[i]) || (i > 0 && !(ref[i].t_s > ref[i - 1].t_s))) {
      return false;
    }
  }
  const std::vector<double> heading = sample_headings(ref, yaw_now_rad);
  out.resize(n + 1, kRefColumns);
  std::size_t seg = 0;
  for (int j = 0; j <= n; ++j) {
    const double t = j * dt;
    while (seg + 2 < ref.size() && ref[seg + 1].t_s < t) {
      ++seg;
    }
    const ReferenceSample& a = ref[seg];
    const ReferenceSample& b = ref[seg + 1];
    double w = (t - a.t_s) / (b.t_s - a.t_s);
    w = std::max(w, 0.0);  // before the first sample: hold it
    out(j, kRefSpeed) = a.speed_mps + w * (b.speed_mps - a.speed_mps);
    out(j, kRefX) = a.x_m + w * (b.x_m - a.x_m);
    out(j, kRefY) = a.y_m + w * (b.y_m - a.y_m);
    out(j, kRefHeading) = heading[seg] + w * (heading[seg + 1] - heading[seg]);
    if (t > ref.back().t_s) {
      // Speed and heading held past the end, position extrapolated along the last segment.
      out(j, kRefSpeed) = b.speed_mps;
      out(j, kRefHeading) = heading[seg + 1];
    }
  }
  return true;
}

std::vector<vehicle::State> operating_points(const vehicle::State& state, const Eigen::MatrixXd& sampled,
                                             Linearization linearization) {
  const auto n = static_cast<int>(sampled.rows()) - 1;
  std::vector<vehicle::State> ops(static_cast<std::size_t>(n + 1), state);
  if (linearization == Linearization::kReference) {
    for (int j = 1; j <= n; ++j) {
      vehicle::State& op = ops[static_cast<std::size_t>(j)];
      op = vehicle::State{};
      op.x_m = sampled(j, kRefX);
      op.y_m = sampled(j, kRefY);
      op.vx_mps = sampled(j, kRefSpeed);
      op.yaw_rad = sampled(j, kRefHeading);
    }
  }
  return ops;
}

namespace {

vehicle::AffineModel zero_yaw_discretisation(double vx, double vy, double yaw_rate, double step_s,
                                             const vehicle::VehicleParams& p) {
  vehicle::State zero_yaw;
  zero_yaw.vx_mps = vx;
  zero_yaw.vy_mps = vy;
  zero_yaw.yaw_rate_radps = yaw_rate;
  return vehicle::discretize_zoh(vehicle::linearize(zero_yaw, vehicle::Input{}, p), step_s);
}

// The zero-yaw model `rotated` in the world frame at op's yaw: with ξ' = M ξ + m, M = diag(R(−ψ), I₄),
// m = −ψ e_ψ, the continuous models agree (f(ξ) = M⁻¹ f(M ξ + m)), hence so do their ZOH discretisations:
// A = M⁻¹ A' M, B = M⁻¹ B', c = M⁻¹ (c' + A' m − m).
vehicle::AffineModel rotate_model(const vehicle::AffineModel& rotated, double yaw_rad) {
  constexpr int kYaw = 4;
  Eigen::Matrix<double, kStateSize, kStateSize> m_inv = Eigen::Matrix<double, kStateSize, kStateSize>::Identity();
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  m_inv.topLeftCorner<2, 2>() << c, -s, s, c;
  vehicle::StateVector shift = vehicle::StateVector::Zero();
  shift(kYaw) = -yaw_rad;
  vehicle::AffineModel out;
  out.A.noalias() = m_inv * rotated.A * m_inv.transpose();
  out.B.noalias() = m_inv * rotated.B;
  out.c.noalias() = m_inv * (rotated.c + rotated.A * shift - shift);
  return out;
}

}  // namespace

vehicle::AffineModel StageModelCache::zero_yaw_model(const vehicle::State& op, double step_s,
                                                     const vehicle::VehicleParams& p) {
  if (op.vy_mps != 0.0 || op.yaw_rate_radps != 0.0 || !(bin_mps_ > 0.0)) {
    return zero_yaw_discretisation(op.vx_mps, op.vy_mps, op.yaw_rate_radps, step_s, p);
  }
  const auto bin = static_cast<long long>(std::llround(op.vx_mps / bin_mps_));
  const auto it = std::lower_bound(models_.begin(), models_.end(), bin,
                                   [](const auto& entry, long long key) { return entry.first < key; });
  if (it != models_.end() && it->first == bin) {
    return it->second;
  }
  constexpr std::size_t kCapacity = 8192;  // ~80 m/s of speeds at 0.01 m/s; beyond it, start afresh
  if (models_.size() >= kCapacity) {
    models_.clear();
  }
  vehicle::AffineModel model = zero_yaw_discretisation(static_cast<double>(bin) * bin_mps_, 0.0, 0.0, step_s, p);
  models_.insert(std::lower_bound(models_.begin(), models_.end(), bin,
                                  [](const auto& entry, long long key) { return entry.first < key; }),
                 {bin, model});
  return model;
}

vehicle::AffineModel stage_model(const vehicle::State& op, double step_s, const vehicle::VehicleParams& p,
                                 std::vector<std::pair<vehicle::State, vehicle::AffineModel>>& cache) {
  // The model at zero yaw (position does not enter A, B or c) ...
  const vehicle::AffineModel* rotated = nullptr;
  for (const auto& [key, model] : cache) {
    if (key.vx_mps == op.vx_mps && key.vy_mps == op.vy_mps && key.yaw_rate_radps == op.yaw_rate_radps) {
      rotated = &model;
      break;
    }
  }
  if (rotated == nullptr) {
    vehicle::State zero_yaw;
    zero_yaw.vx_mps = op.vx_mps;
    zero_yaw.vy_mps = op.vy_mps;
    zero_yaw.yaw_rate_radps = op.yaw_rate_radps;
    cache.emplace_back(zero_yaw, zero_yaw_discretisation(op.vx_mps, op.vy_mps, op.yaw_rate_radps, step_s, p));
    rotated = &cache.back().second;
  }
  // ... in the world frame.
  return rotate_model(*rotated, op.yaw_rad);
}

CondensedQp build_condensed_qp(const vehicle::State& state, const Eigen::MatrixXd& reference,
                               const std::vector<vehicle::State>& ops, const MpcConfig& cfg,
                               const vehicle::VehicleParams& p, StageModelCache* models) {
  const int n = cfg.horizon_steps;
  assert(reference.rows() == n && static_cast<int>(ops.size()) == n + 1);
  CondensedQp qp;
  qp.horizon = n;
  qp.n_u = kInputSize * n;
  qp.n_s = kSoftPerStage * n;
  qp.rho1 = cfg.slack_weight_linear;
  qp.rho2 = cfg.slack_weight_quadratic;
  const vehicle::StateVector x0 = vehicle::to_vector(state);

  // Prediction with the stage models ξ_{k+1} = A_k ξ_k + B_k u_k + c_k: free_{k+1} = A_k free_k + c_k, and
  // Γ_{k+1,j} = Φ(k+1, j+1) B_j (Φ the product of the stage matrices in between), built as Γ_{k+1,k} = B_k,
  // Γ_{k+1,j} = A_k Γ_{k,j}.
  qp.Gamma = Eigen::MatrixXd::Zero(kStateSize * n, qp.n_u);
  qp.free_response.resize(kStateSize * n);
  std::vector<std::pair<vehicle::State, vehicle::AffineModel>> cache;
  Eigen::Matrix<double, kStateSize, 1> xf = x0;
  for (int k = 0; k < n; ++k) {
    const vehicle::State& op = ops[static_cast<std::size_t>(k)];
    const bool binned = models != nullptr && op.vy_mps == 0.0 && op.yaw_rate_radps == 0.0;
    const vehicle::AffineModel model = binned ? rotate_model(models->zero_yaw_model(op, cfg.step_s, p), op.yaw_rad)
                                              : stage_model(op, cfg.step_s, p, cache);
    xf = model.A * xf + model.c;
    qp.free_response.segment<kStateSize>(kStateSize * k) = xf;
    for (int j = 0; j < k; ++j) {
      qp.Gamma.block<kStateSize, kInputSize>(kStateSize * k, kInputSize * j).noalias() =
          model.A * qp.Gamma.block<kStateSize, kInputSize>(kStateSize * (k - 1), kInputSize * j);
    }
    qp.Gamma.block<kStateSize, kInputSize>(kStateSize * k, kInputSize * k) = model.B;
  }

  // Tracking cost Σ ‖C ξ_k − r_k‖²_Q + ‖u_{k−1}‖²_R with C picking [vx, x, y] (Eq. 19a).
  const int idx[3] = {2, 0, 1};
  const double q[3] = {cfg.weight_vx, cfg.weight_x, cfg.weight_y};
  qp.H = Eigen::MatrixXd::Zero(qp.n_u, qp.n_u);
  qp.f = Eigen::VectorXd::Zero(qp.n_u);
  qp.c0 = 0.0;
  for (int k = 0; k < n; ++k) {
    const Eigen::Index cols = kInputSize * (k + 1);
    for (int o = 0; o < 3; ++o) {
      const int row = kStateSize * k + idx[o];
      const auto g = qp.Gamma.row(row).head(cols);
      const double e0 = qp.free_response(row) - reference(k, o);
      // Lower triangle only (half the work); mirrored below.
      qp.H.topLeftCorner(cols, cols).selfadjointView<Eigen::Lower>().rankUpdate(g.transpose(), 2.0 * q[o]);
      qp.f.head(cols) += 2.0 * q[o] * e0 * g.transpose();
      qp.c0 += q[o] * e0 * e0;
    }
    qp.H(kInputSize * k, kInputSize * k) += 2.0 * cfg.weight_ax;
    qp.H(kInputSize * k + 1, kInputSize * k + 1) += 2.0 * cfg.weight_steer;
  }
  for (Eigen::Index j = 1; j < qp.n_u; ++j) {
    for (Eigen::Index i = 0; i < j; ++i) {
      qp.H(i, j) = qp.H(j, i);
    }
  }

  // Soft constraints (Eqs. 19c–e), linear in the states with vx frozen at the linearisation speed of the
  // state they constrain (operating point j for ξ_j).
  const auto speed = [&ops](int j) { return std::max(ops[static_cast<std::size_t>(j)].vx_mps, 1.0); };
  const double lf = p.cg_to_front_m;
  const double lr = p.cg_to_rear_m;
  const double alpha_f_max = vehicle::front_slip_limit_rad(p);
  const double alpha_r_max = vehicle::rear_slip_limit_rad(p);
  qp.G = Eigen::MatrixXd::Zero(qp.n_s, qp.n_u);
  qp.offset.resize(qp.n_s);
  qp.bound.resize(qp.n_s);
  qp.row_cols.resize(qp.n_s);
  for (int k = 0; k < n; ++k) {
    const int r = kSoftPerStage * k;
    // α_f,k = δ_k − (vy_k + l_f γ_k)/v_k with ξ_0 the measured state.
    const double v = speed(k);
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
    // γ_{k+1}, bounded by μg/v_{k+1}.
    const int base = kStateSize * k;
    const double v_next = speed(k + 1);
    qp.G.row(r + 1) = qp.Gamma.row(base + 5);
    qp.offset(r + 1) = qp.free_response(base + 5);
    qp.bound(r + 1) = vehicle::yaw_rate_limit_radps(v_next, p);
    qp.row_cols[r + 1] = kInputSize * (k + 1);
    // α_r,k+1 = −(vy − l_r γ)/v_{k+1}.
    qp.G.row(r + 2) = -(qp.Gamma.row(base + 3) - lr * qp.Gamma.row(base + 5)) / v_next;
    qp.offset(r + 2) = -(qp.free_response(base + 3) - lr * qp.free_response(base + 5)) / v_next;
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
