#pragma once
// Loading the planner's predictors with their calibrations (DESIGN.md §7): a learned model file, or
// constant velocity, each with the calibration file that `iaplan calibrate` wrote for exactly that model.

#include "iaplan/common/prediction.hpp"

#include <map>
#include <memory>
#include <string>

namespace iaplan::config {
class Section;
}

namespace iaplan::pipeline {

/// One entry of the `predictors:` config section.
struct PredictorFiles {
  std::string model;        ///< model file; empty or "constant_velocity": the constant-velocity predictor
  std::string calibration;  ///< calibration file; empty: no error regions
};

/// Reads the `predictors:` section (NAME: {model: FILE, calibration: FILE}); relative paths are resolved
/// against `config_dir`. Entries: the built-in `cv` (constant velocity, no calibration unless given) plus
/// the file's.
std::map<std::string, PredictorFiles> load_predictor_files(config::Section section, const std::string& config_dir);

/// The identity a calibration file records for a predictor: "constant_velocity", or the FNV-1a checksum of
/// the model file's bytes.
std::string predictor_identity(const PredictorFiles& files);

/// Loads the predictor and attaches its calibration. Throws InputError naming both files when the
/// calibration belongs to another model, and naming the file for anything unreadable. `threads`: torch
/// intra-op threads (1 in batch workers).
std::shared_ptr<const HdvPredictor> load_predictor(const std::string& name, const PredictorFiles& files,
                                                   int threads = 1);

}  // namespace iaplan::pipeline
