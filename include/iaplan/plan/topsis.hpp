#pragma once
// TOPSIS (Hwang & Yoon 1981), used by the planner to choose among feasible candidates (paper Section IV-B).

#include <vector>

namespace iaplan::plan {

enum class CriterionKind { kCost, kBenefit };

struct TopsisResult {
  /// Closeness coefficient C_i = D⁻_i / (D⁺_i + D⁻_i) ∈ [0, 1] per alternative (1 = ideal).
  std::vector<double> closeness;
  /// Weighted normalised decision matrix v_ij = w_j x_ij / ‖x_·j‖₂ (rows = alternatives), for logging.
  std::vector<std::vector<double>> weighted;
  /// Index of the alternative with the largest closeness; ties go to the lowest index. −1 if no alternative.
  int best = -1;
};

/// Ranks `alternatives` (rows; every row the same length as `weights` and `kinds`) by TOPSIS with vector
/// normalisation. Weights are used as given (TOPSIS is invariant to scaling them all); they must be ≥ 0.
/// Degenerate cases, never NaN: a column of zeros normalises to zeros (it cannot discriminate); when an
/// alternative coincides with both the ideal and the anti-ideal point (one alternative, or all identical in
/// the weighted criteria) its closeness is 1. Preconditions (asserted): consistent sizes, finite entries,
/// non-negative weights. Cost criteria are expected to be ≥ 0 (as all of the planner's indicators are).
TopsisResult topsis(const std::vector<std::vector<double>>& alternatives, const std::vector<double>& weights,
                    const std::vector<CriterionKind>& kinds);

}  // namespace iaplan::plan
