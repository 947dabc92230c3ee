#pragma once
// The predictor interface shared by the planner (plan/) and the learned predictor (predict/), and the scene
// representation both read. Everything here is in the predictor frame (DESIGN.md §3): road-aligned, origin
// at the AV's current arc length along the road reference line, s forward along the road, d to the left of
// the reference line (the right edge of the rightmost lane), metres and seconds.

#include <array>
#include <string>
#include <vector>

namespace iaplan {

/// Sampling of predictor inputs and outputs (DESIGN.md §3): 5 Hz, 3 s of history, 5 s of horizon.
inline constexpr int kHistoryPoints = 16;  ///< history samples including "now", oldest first
inline constexpr int kHorizonPoints = 25;  ///< future samples t = 0.2 s ... 5.0 s
inline constexpr double kPredictorStep_s = 0.2;
inline constexpr int kRoadPoints = 24;  ///< road samples per scene
inline constexpr double kRoadSpacing_m = 10.0;
inline constexpr double kRoadBehind_m = 30.0;  ///< first road sample this far behind the rearmost vehicle
/// Neighbours of the target HDV a scene can hold (the scene encoder's K ≤ this; docs/dataset_format.md).
inline constexpr int kMaxNeighbours = 8;
/// A vehicle is a neighbour of the target only within this longitudinal distance of it now.
inline constexpr double kNeighbourRange_m = 60.0;

/// A point in the road-aligned predictor frame.
struct RoadPoint2 {
  double s_m = 0.0;
  double d_m = 0.0;
};

/// A vehicle's kinematic state in the predictor frame.
struct RoadState {
  double s_m = 0.0;
  double d_m = 0.0;
  double vs_mps = 0.0;  ///< ds/dt
  double vd_mps = 0.0;  ///< dd/dt
};

/// One road sample: lateral positions of the target HDV's lane centre and of the road's outer edges at
/// arc length s_m, the speed limit and the reference line's curvature there. `valid` is false past the end
/// of the road (the predictor masks such points).
struct RoadSample {
  double s_m = 0.0;
  double centre_d_m = 0.0;
  double left_d_m = 0.0;
  double right_d_m = 0.0;
  double speed_limit_mps = 0.0;
  double curvature_1pm = 0.0;
  bool valid = false;
};

/// The history of one neighbour of the target HDV (a vehicle other than the AV and the target).
struct NeighbourHistory {
  std::array<RoadState, kHistoryPoints> history{};  ///< oldest first, as the scene's histories
  std::array<bool, kHistoryPoints> valid{};         ///< all false: no neighbour in this slot
  bool present() const { return valid[kHistoryPoints - 1]; }
};

/// Everything the predictor observes about one AV–HDV pair at one instant.
struct PredictionScene {
  std::array<RoadState, kHistoryPoints> av_history{};  ///< oldest first; last entry is "now"
  std::array<RoadState, kHistoryPoints> hdv_history{};
  std::array<bool, kHistoryPoints> av_history_valid{};  ///< false where the vehicle was not yet observed
  std::array<bool, kHistoryPoints> hdv_history_valid{};
  std::array<RoadSample, kRoadPoints> road{};
  /// The target HDV's neighbours in the order of select_neighbours (a slot is present when observed now);
  /// the pairwise predictor ignores them, the scene encoder reads the first PredictorConfig::neighbours.
  std::array<NeighbourHistory, kMaxNeighbours> neighbours{};
};

/// The speed limit of the target HDV's lane at its position now [m/s] (the scene's valid road sample nearest
/// it; NaN without one): what ErrorRegions classes by.
double hdv_speed_limit_mps(const PredictionScene& scene);

/// A vehicle that may be a neighbour of the target: its state now and its lane index (−1 off the road).
struct NeighbourCandidate {
  RoadState now;
  int lane = -1;
};

/// The target's neighbours among `candidates` (which exclude the AV and the target), at most `k`, within
/// kNeighbourRange_m longitudinally: first the nearest leader and follower in the target's own lane, then in
/// the lane to its left and to its right (the slots of CS-LSTM's grid nearest the target), then the remaining
/// candidates by distance in (s, d). Returns indices into `candidates`; deterministic (ties by index).
std::vector<int> select_neighbours(const RoadState& target, int target_lane,
                                   const std::vector<NeighbourCandidate>& candidates, int k = kMaxNeighbours);

/// A candidate AV plan as the predictor sees it: positions at t = 0.2 s ... 5.0 s.
using PlanPath = std::array<RoadPoint2, kHorizonPoints>;
/// A predicted HDV trajectory at the same instants.
using PredictedPath = std::array<RoadPoint2, kHorizonPoints>;

/// Symmetric 2×2 covariance of a prediction error in (s, d) [m²].
struct Covariance2 {
  double ss = 0.0;
  double sd = 0.0;
  double dd = 0.0;
};

/// The calibrated error region of one horizon step (DESIGN.md §7): the points x with
/// (x − p − bias)ᵀ covariance⁻¹ (x − p − bias) ≤ radius², p the predicted position. For a Gaussian error
/// with covariance Σ and zero mean, radius = √χ²₂(confidence) gives the paper's ellipse (Eq. 7); a
/// split-conformal calibration (uq/calibration.hpp) chooses radius so that the stated share of calibration
/// errors falls inside.
struct StepUncertainty {
  Covariance2 covariance;  ///< error covariance in (s, d) [m²]
  double radius = 0.0;     ///< Mahalanobis radius of the region [-]
  RoadPoint2 bias;         ///< mean error, truth − prediction [m]
};

/// A predictor's calibrated regions, optionally conditioned on the road (a Mondrian split-conformal
/// calibration, uq/calibration.hpp): class i holds the HDVs whose lane's speed limit at their position lies
/// in [edge[i-1], edge[i]) (the first from 0, the last without bound), each class with regions fitted on its
/// own errors, so that the stated coverage holds per class and not only on the mix the calibration saw.
/// Without classes every HDV gets `pooled`.
struct ErrorRegions {
  std::vector<StepUncertainty> pooled;                ///< empty (no uncertainty) or kHorizonPoints entries
  std::vector<double> speed_limit_edges_mps;          ///< ascending class edges [m/s]; empty: no classes
  std::vector<std::vector<StepUncertainty>> classes;  ///< speed_limit_edges_mps.size() + 1 entries, or none

  bool empty() const { return pooled.empty(); }
  /// The regions of an HDV in a lane with this speed limit (`pooled` without classes or for a non-finite one).
  const std::vector<StepUncertainty>& for_speed_limit(double speed_limit_mps) const;
  /// The class index of a speed limit (0 without classes).
  int speed_class(double speed_limit_mps) const;
};

enum class PredictionStatus {
  kOk,
  kInvalidInput,  ///< the request itself was malformed (e.g. no plans)
  kNonFinite,     ///< the model produced NaN or Inf
  kModelError,    ///< the model raised an error
};

const char* to_string(PredictionStatus status);

/// K predicted HDV trajectories, one per candidate plan, in the order of the plans. `step_uncertainty` is
/// either empty (no uncertainty model) or holds one error region per horizon step, shared by all K.
struct PredictionResult {
  PredictionStatus status = PredictionStatus::kOk;
  std::string message;
  std::vector<PredictedPath> hdv;
  std::vector<StepUncertainty> step_uncertainty;

  bool ok() const { return status == PredictionStatus::kOk; }
};

/// How the HDV responds to each candidate AV plan. Implementations: a constant-velocity baseline (plan/)
/// and the learned interaction-aware transformer (predict/). Must be deterministic; must not throw for
/// run-time failures (return a status instead). One call predicts all K plans (batched).
class HdvPredictor {
 public:
  virtual ~HdvPredictor() = default;
  virtual PredictionResult predict(const PredictionScene& scene, const std::vector<PlanPath>& plans) const = 0;
  /// Every scene's HDV against the same K plans: one result per scene, in order. The default calls
  /// predict() per scene; the learned predictor runs all M × K in one batch.
  virtual std::vector<PredictionResult> predict_many(const std::vector<PredictionScene>& scenes,
                                                     const std::vector<PlanPath>& plans) const;
  virtual std::string name() const = 0;
  /// Whether results carry step_uncertainty (a calibration is attached).
  virtual bool has_uncertainty() const = 0;
};

}  // namespace iaplan
