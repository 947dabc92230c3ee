#pragma once
// Error-ellipse geometry (paper Section III-C, Eqs. 7–8; DESIGN.md §7). Works in any Cartesian 2-D frame; the
// planner uses the road-aligned predictor frame (first coordinate s, second d, metres).

#include "iaplan/common/prediction.hpp"

namespace iaplan::uq {

/// A point or direction in a 2-D Cartesian frame [m].
struct Vec2 {
  double x = 0.0;
  double y = 0.0;
};

/// An ellipse: centre, semi-axes (semi_major_m ≥ semi_minor_m ≥ 0) and the angle of the major axis from the
/// frame's first axis, counter-clockwise, in (−π/2, π/2] [rad]. Semi-axes of zero are allowed (a segment or a
/// point: the prediction is treated as exact in that direction).
struct Ellipse {
  Vec2 centre;
  double semi_major_m = 0.0;
  double semi_minor_m = 0.0;
  double angle_rad = 0.0;
};

/// The χ² quantile with two degrees of freedom for a confidence level p ∈ (0, 1): F = −2 ln(1 − p)
/// (0.95 → 5.991). The paper's Eq. (7) right-hand side.
double chi_square_2dof(double confidence);

/// The confidence ellipse of a 2-D Gaussian error with covariance `cov` [m²] centred at `centre`: semi-axes
/// √(F η₁), √(F η₂) with η₁ ≥ η₂ the eigenvalues of cov and F = chi_square_2dof(confidence) (Eq. 7), rotated
/// by the major eigenvector's angle computed with atan2 (Eq. 8 without the quadrant ambiguity).
/// Precondition: finite entries, confidence ∈ (0, 1). Slightly negative eigenvalues (a covariance that is
/// positive semi-definite only up to rounding) are clamped to zero.
Ellipse ellipse_from_covariance(const Covariance2& cov, double confidence, Vec2 centre = {});

/// The ellipse {x : (x − centre)ᵀ cov⁻¹ (x − centre) ≤ radius²}: semi-axes radius·√η (Eq. 7 with F = radius²).
Ellipse ellipse_from_radius(const Covariance2& cov, double radius, Vec2 centre = {});

/// The calibrated region of one horizon step around the predicted position `predicted` (road frame):
/// centre predicted + bias, semi-axes radius·√η (see StepUncertainty).
Ellipse ellipse_from_uncertainty(const StepUncertainty& u, Vec2 predicted);

/// Whether p lies inside the ellipse or on its boundary (a degenerate ellipse contains its segment/point).
bool contains(const Ellipse& e, Vec2 p);

/// The point of the ellipse's boundary closest to p, for p inside or outside (Eberly, "Distance from a point
/// to an ellipse": the root of the Lagrange condition, found by monotone Newton iteration instead of his
/// bisection). Always finite.
Vec2 nearest_point_on_boundary(const Ellipse& e, Vec2 p);

/// The point of the filled ellipse closest to p: p itself when inside, else nearest_point_on_boundary.
Vec2 nearest_point(const Ellipse& e, Vec2 p);

/// Distance from p to the filled ellipse [m]; 0 inside.
double distance_to_ellipse(const Ellipse& e, Vec2 p);

/// Distance from the centre to the boundary along the direction `direction_rad` (frame angle) [m]: the
/// paper's L_ell when the direction points from the HDV's predicted position to the AV.
double radius_in_direction(const Ellipse& e, double direction_rad);

/// An ellipse with its rotation precomputed, for evaluating many points against the same ellipse (the planner
/// checks every candidate against the same per-step ellipses). Same results as the free functions.
class PreparedEllipse {
 public:
  PreparedEllipse() = default;
  explicit PreparedEllipse(const Ellipse& e);
  const Ellipse& ellipse() const { return e_; }
  /// Moves the centre (rotation and axes unchanged).
  void set_centre(Vec2 centre) { e_.centre = centre; }
  bool contains(Vec2 p) const;
  Vec2 nearest_point(Vec2 p) const;
  Vec2 nearest_point_on_boundary(Vec2 p) const;
  /// radius_in_direction for a unit direction vector (ux, uy) instead of an angle.
  double radius_along(double ux, double uy) const;

 private:
  Ellipse e_;
  double cos_ = 1.0;
  double sin_ = 0.0;
  // First-quadrant problem constants (Eberly): axes ordered e0 ≥ e1, swapped_ when the minor axis is first.
  bool swapped_ = false;
  double e0_ = 0.0;
  double e1_ = 0.0;
  double inv_e0_ = 0.0;
  double inv_e1_ = 0.0;
  double r0_ = 1.0;
  double denom0_ = 0.0;
};

}  // namespace iaplan::uq
