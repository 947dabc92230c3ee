#include "iaplan/plan/topsis.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace iaplan::plan {

TopsisResult topsis(const std::vector<std::vector<double>>& alternatives, const std::vector<double>& weights,
                    const std::vector<CriterionKind>& kinds) {
  TopsisResult r;
  const std::size_t m = alternatives.size();
  const std::size_t n = weights.size();
  assert(kinds.size() == n);
  if (m == 0) {
    return r;
  }
  // Step 1: column norms (vector normalisation).
  std::vector<double> norm(n, 0.0);
  for (const auto& row : alternatives) {
    assert(row.size() == n);
    for (std::size_t j = 0; j < n; ++j) {
      assert(std::isfinite(row[j]));
      norm[j] += row[j] * row[j];
    }
  }
  for (double& v : norm) {
    v = std::sqrt(v);
  }
  // Step 2: weighted normalised matrix.
  r.weighted.assign(m, std::vector<double>(n, 0.0));
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      assert(weights[j] >= 0.0);
      r.weighted[i][j] = norm[j] > 0.0 ? weights[j] * alternatives[i][j] / norm[j] : 0.0;
    }
  }
  // Step 3: ideal (best) and anti-ideal (worst) points.
  std::vector<double> ideal(n);
  std::vector<double> anti(n);
  for (std::size_t j = 0; j < n; ++j) {
    double lo = r.weighted[0][j];
    double hi = r.weighted[0][j];
    for (std::size_t i = 1; i < m; ++i) {
      lo = std::min(lo, r.weighted[i][j]);
      hi = std::max(hi, r.weighted[i][j]);
    }
    const bool cost = kinds[j] == CriterionKind::kCost;
    ideal[j] = cost ? lo : hi;
    anti[j] = cost ? hi : lo;
  }
  // Steps 4–5: separations and closeness.
  r.closeness.assign(m, 0.0);
  for (std::size_t i = 0; i < m; ++i) {
    double dp = 0.0;
    double dm = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      dp += (r.weighted[i][j] - ideal[j]) * (r.weighted[i][j] - ideal[j]);
      dm += (r.weighted[i][j] - anti[j]) * (r.weighted[i][j] - anti[j]);
    }
    dp = std::sqrt(dp);
    dm = std::sqrt(dm);
    r.closeness[i] = (dp + dm) > 0.0 ? dm / (dp + dm) : 1.0;
  }
  r.best = 0;
  for (std::size_t i = 1; i < m; ++i) {
    if (r.closeness[i] > r.closeness[r.best]) {
      r.best = static_cast<int>(i);
    }
  }
  return r;
}

}  // namespace iaplan::plan
