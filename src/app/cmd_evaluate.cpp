// iaplan evaluate: ADE/FDE/RMSE of models and of the kinematic baselines on one dataset.
#include "app/cli_checks.hpp"
#include "app/command_registry.hpp"
#include "iaplan/common/files.hpp"
#include "iaplan/predict/dataset.hpp"
#include "iaplan/predict/evaluation.hpp"

#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace iaplan::app {
namespace {

struct EvaluateArgs {
  std::vector<std::string> models;
  std::string data;
  std::string json;
  int threads = 1;
};

CommandRegistration reg{
    "evaluate", [](CLI::App& app) {
      auto args = std::make_shared<EvaluateArgs>();
      auto* cmd = app.add_subcommand("evaluate", "Evaluate predictors and baselines (ADE/FDE/RMSE)");
      cmd->add_option("--model", args->models, "NAME=FILE, repeatable (baselines are always included)")
          ->check(checks::model_spec());
      cmd->add_option("--data", args->data, "Dataset directory")->required()->check(checks::existing_directory());
      cmd->add_option("--json", args->json, "JSON output file")->required()->check(checks::output_file());
      cmd->add_option("--threads", args->threads, "Torch threads")
          ->check(checks::integer_in(1, 256, "a thread count in [1, 256]"));
      cmd->callback([args] {
        std::vector<predict::ModelSpec> specs;
        for (const auto& m : args->models) specs.push_back(predict::parse_model_spec(m));
        const predict::Dataset data = predict::read_dataset(args->data);
        const predict::EvaluationTable table = predict::evaluate_models(data, specs, args->threads);
        std::cout << predict::to_markdown(table);
        write_file_atomic(args->json, predict::to_json(table));
      });
    }};

}  // namespace
}  // namespace iaplan::app
