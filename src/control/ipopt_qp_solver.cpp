#include "ipopt_qp_solver.hpp"

#ifndef HAVE_CSTDDEF
#define HAVE_CSTDDEF
#endif
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpIpoptData.hpp>
#include <coin/IpTNLP.hpp>

#include <chrono>
#include <mutex>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace iaplan::control {
namespace {

using Ipopt::Index;
using Ipopt::Number;

std::mutex& ipopt_mutex() {
  static std::mutex m;
  return m;
}

class CondensedTnlp : public Ipopt::TNLP {
 public:
  CondensedTnlp(const CondensedQp& qp, const QpIterate& start, bool timed,
                std::chrono::steady_clock::time_point deadline)
      : qp_(qp), start_(start), timed_(timed), deadline_(deadline) {
    qp_.row_bounds(row_lower_, row_upper_);
    nnz_jac_ = 0;
    for (int i = 0; i < qp_.n_s; ++i) {
      nnz_jac_ += 2 * (qp_.row_cols[i] + 1);
    }
    nnz_h_ = qp_.n_u * (qp_.n_u + 1) / 2 + qp_.n_s;
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = qp_.n_z();
    m = qp_.n_rows();
    nnz_jac_g = nnz_jac_;
    nnz_h_lag = nnz_h_;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l, Number* g_u) override {
    for (int i = 0; i < qp_.n_u; ++i) {
      x_l[i] = qp_.u_lower(i);
      x_u[i] = qp_.u_upper(i);
    }
    for (int i = qp_.n_u; i < n; ++i) {
      x_l[i] = 0.0;
      x_u[i] = 2e19;
    }
    for (int i = 0; i < m; ++i) {
      g_l[i] = row_lower_(i);
      g_u[i] = row_upper_(i);
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_l, Number* z_u, Index m,
                          bool init_lambda, Number* lambda) override {
    if (init_x) {
      for (int i = 0; i < n; ++i) {
        x[i] = start_.z(i);
      }
    }
    if (init_z) {
      if (!start_.has_duals()) {
        return false;
      }
      for (int i = 0; i < n; ++i) {
        z_l[i] = start_.z_lower(i);
        z_u[i] = start_.z_upper(i);
      }
    }
    if (init_lambda) {
      if (!start_.has_duals()) {
        return false;
      }
      for (int i = 0; i < m; ++i) {
        lambda[i] = start_.lambda(i);
      }
    }
    return true;
  }

  bool eval_f(Index n, const Number* x, bool, Number& obj) override {
    obj = qp_.objective(Eigen::Map<const Eigen::VectorXd>(x, n));
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool, Number* grad) override {
    Eigen::Map<Eigen::VectorXd>(grad, n) = qp_.gradient(Eigen::Map<const Eigen::VectorXd>(x, n));
    return true;
  }

  bool eval_g(Index n, const Number* x, bool, Index m, Number* g) override {
    Eigen::Map<Eigen::VectorXd>(g, m) = qp_.constraints(Eigen::Map<const Eigen::VectorXd>(x, n));
    return true;
  }

  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index* i_row, Index* j_col, Number* values) override {
    int e = 0;
    for (int i = 0; i < qp_.n_s; ++i) {
      for (int side = 0; side < 2; ++side) {
        const int row = 2 * i + side;
        for (int j = 0; j < qp_.row_cols[i]; ++j) {
          if (values == nullptr) {
            i_row[e] = row;
            j_col[e] = j;
          } else {
            values[e] = qp_.G(i, j);
          }
          ++e;
        }
        if (values == nullptr) {
          i_row[e] = row;
          j_col[e] = qp_.n_u + i;
        } else {
          values[e] = side == 0 ? -1.0 : 1.0;
        }
        ++e;
      }
    }
    return true;
  }

  bool eval_h(Index, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index, Index* i_row,
              Index* j_col, Number* values) override {
    int e = 0;
    for (int i = 0; i < qp_.n_u; ++i) {
      for (int j = 0; j <= i; ++j) {
        if (values == nullptr) {
          i_row[e] = i;
          j_col[e] = j;
        } else {
          values[e] = obj_factor * qp_.H(i, j);
        }
        ++e;
      }
    }
    for (int i = 0; i < qp_.n_s; ++i) {
      const int k = qp_.n_u + i;
      if (values == nullptr) {
        i_row[e] = k;
        j_col[e] = k;
      } else {
        values[e] = obj_factor * 2.0 * qp_.rho2;
      }
      ++e;
    }
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number, Number, Number, Number, Number, Number, Number,
                             Number, Index, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    iterations_ = iter;
    if (timed_ && std::chrono::steady_clock::now() >= deadline_) {
      deadline_hit_ = true;
      return false;
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number* z_l, const Number* z_u, Index m,
                         const Number*, const Number* lambda, Number obj, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    result_.z = Eigen::Map<const Eigen::VectorXd>(x, n);
    result_.z_lower = Eigen::Map<const Eigen::VectorXd>(z_l, n);
    result_.z_upper = Eigen::Map<const Eigen::VectorXd>(z_u, n);
    result_.lambda = Eigen::Map<const Eigen::VectorXd>(lambda, m);
    objective_ = obj;
  }

  const QpIterate& result() const { return result_; }
  double objective() const { return objective_; }
  bool deadline_hit() const { return deadline_hit_; }
  int iterations() const { return iterations_; }

 private:
  const CondensedQp& qp_;
  const QpIterate& start_;
  bool timed_ = false;
  std::chrono::steady_clock::time_point deadline_;
  Eigen::VectorXd row_lower_;
  Eigen::VectorXd row_upper_;
  int nnz_jac_ = 0;
  int nnz_h_ = 0;
  QpIterate result_;
  double objective_ = 0.0;
  bool deadline_hit_ = false;
  int iterations_ = 0;
};

Ipopt::SmartPtr<Ipopt::IpoptApplication> make_application(bool warm) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  auto& o = *app->Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");
  o.SetStringValue("hessian_constant", "yes");
  o.SetStringValue("jac_c_constant", "yes");
  o.SetStringValue("jac_d_constant", "yes");
  o.SetStringValue("mehrotra_algorithm", "yes");
  if (warm) {
    o.SetStringValue("warm_start_init_point", "yes");
    o.SetNumericValue("warm_start_bound_push", 1e-6);
    o.SetNumericValue("warm_start_bound_frac", 1e-6);
    o.SetNumericValue("warm_start_slack_bound_push", 1e-6);
    o.SetNumericValue("warm_start_slack_bound_frac", 1e-6);
    o.SetNumericValue("warm_start_mult_bound_push", 1e-6);
  }
  app->Initialize();
  return app;
}

struct Applications {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> cold = make_application(false);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> warm = make_application(true);
};

// One application per mode, created once and reused (option parsing and set-up are not free).
Applications& applications() {
  static Applications apps;
  return apps;
}

}  // namespace

void prepare_ipopt() {
  std::lock_guard<std::mutex> lock(ipopt_mutex());
  applications();
#if defined(__GLIBC__)
  // Every solve builds a new Ipopt algorithm and MUMPS instance, allocating and freeing a few MB; glibc then
  // trims the top of the heap and the next solve page-faults it back in (brk, page faults and malloc were
  // about a third of a warm solve's profile). Keeping 64 MiB of padding at the top of the heap made warm
  // solves ~20 % faster (BM_MpcSolveWarm/20, BM_ClosedLoopEpisode). Process-wide, set once.
  static const bool padded = [] { return mallopt(M_TOP_PAD, 64 << 20) == 1; }();
  (void)padded;
#endif
}

QpSolution solve_qp_ipopt(const CondensedQp& qp, const QpIterate& start, const QpSolverOptions& options) {
  std::lock_guard<std::mutex> lock(ipopt_mutex());
  // The real-time deadline runs from when this solve holds the solver, not while it waits for another's.
  std::chrono::steady_clock::time_point deadline{};
  if (options.timed) {
    deadline = std::chrono::steady_clock::now() +
               std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                   std::chrono::duration<double>(options.deadline_s > 0.0 ? options.deadline_s : 0.0));
  }
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = start.has_duals() ? applications().warm : applications().cold;
  app->Options()->SetIntegerValue("max_iter", options.max_iterations);
  app->Options()->SetNumericValue("tol", options.tolerance);

  Ipopt::SmartPtr<CondensedTnlp> tnlp = new CondensedTnlp(qp, start, options.timed, deadline);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(tnlp)));
  QpSolution out;
  out.raw_status = static_cast<int>(status);
  out.deadline_hit = tnlp->deadline_hit();
  out.iterations = tnlp->iterations();
  out.objective = tnlp->objective();
  out.iterate = tnlp->result();
  return out;
}

}  // namespace iaplan::control
