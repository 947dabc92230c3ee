#include "iaplan/pipeline/predictors.hpp"

#include "iaplan/pipeline/calibration_data.hpp"

#include "iaplan/common/error.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/config/reader.hpp"
#include "iaplan/plan/constant_velocity_predictor.hpp"
#include "iaplan/predict/transformer_predictor.hpp"
#include "iaplan/uq/calibration.hpp"

#include <filesystem>

namespace iaplan::pipeline {
namespace {

constexpr const char* kConstantVelocity = "constant_velocity";

bool is_constant_velocity(const PredictorFiles& files) {
  return files.model.empty() || files.model == kConstantVelocity;
}

}  // namespace

std::string predictor_identity(const PredictorFiles& files) {
  if (is_constant_velocity(files)) {
    return kConstantVelocity;
  }
  return fnv1a_hex(read_file(files.model));
}

uq::Calibration read_matching_calibration(const std::string& name, const PredictorFiles& files) {
  uq::Calibration calibration = uq::read_calibration(files.calibration);
  const std::string identity = predictor_identity(files);
  const std::string recorded = calibration.model_checksum.empty() ? calibration.predictor : calibration.model_checksum;
  if (recorded != identity) {
    throw InputError("predictor '" + name + "': calibration '" + files.calibration + "' was made for '" +
                     calibration.predictor + "' (" + recorded + "), not for '" +
                     (is_constant_velocity(files) ? std::string(kConstantVelocity) : files.model) + "' (" + identity +
                     "); run iaplan calibrate for this model");
  }
  return calibration;
}

std::shared_ptr<const HdvPredictor> load_predictor(const std::string& name, const PredictorFiles& files, int threads) {
  ErrorRegions regions;
  if (!files.calibration.empty()) {
    regions = uq::error_regions(read_matching_calibration(name, files));
  }
  if (is_constant_velocity(files)) {
    return std::make_shared<plan::ConstantVelocityPredictor>(regions);
  }
  auto model = predict::TransformerPredictor::load(files.model, nullptr, threads);
  model->set_error_regions(regions);
  return std::shared_ptr<const HdvPredictor>(std::move(model));
}

}  // namespace iaplan::pipeline
