# The experiment engine: the application's config (every stage's section of one YAML file) and the AV policy it
# asks for, closed-loop episodes as the batch engine's work, paired experiments over variants with their
# metrics, tables and summaries, and counterfactual re-simulation. Runs its batches with iaplan::runs.
iaplan_library(experiment
  SOURCES app_config.cpp experiment_config.cpp make_policy.cpp metric_fields.cpp episode_runner.cpp
          experiment.cpp experiment_tables.cpp counterfactual.cpp counterfactual_aggregate.cpp
          counterfactual_report.cpp
  DEPS iaplan::common iaplan::config iaplan::sim iaplan::data iaplan::runs iaplan::plan iaplan::control
       iaplan::predict iaplan::pipeline nlohmann_json::nlohmann_json)
