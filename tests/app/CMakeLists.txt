iaplan_test(test_cli SOURCES test_cli.cpp DEPS iaplan::common nlohmann_json::nlohmann_json LABELS sumo)
iaplan_test(test_config_files SOURCES test_config_files.cpp DEPS iaplan::experiment)
iaplan_test(test_metric_fields SOURCES test_metric_fields.cpp DEPS iaplan::experiment nlohmann_json::nlohmann_json)
iaplan_test(test_experiment_cli SOURCES test_experiment_cli.cpp DEPS iaplan::common nlohmann_json::nlohmann_json
  LABELS sumo TIMEOUT 600)

# The Python figure and replay scripts on a tiny experiment (real SUMO, headless; Debian's /usr/bin/python3).
add_test(NAME figure_scripts
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_figure_scripts.sh $<TARGET_FILE:iaplan> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/figure_scripts)
set_tests_properties(figure_scripts PROPERTIES TIMEOUT 180 LABELS sumo)
iaplan_test(test_cli_errors SOURCES test_cli_errors.cpp DEPS iaplan::common)
iaplan_test(test_bad_input SOURCES test_bad_input.cpp DEPS iaplan::data nlohmann_json::nlohmann_json LABELS sumo)
# The worker pool on its own (function tasks, a stop on SIGINT, command tasks running this test binary).
iaplan_test(test_worker_pool SOURCES test_worker_pool.cpp DEPS iaplan::runs)
# The batch engine with plain-function episodes: manifest, lost workers, shards, resume (no SUMO, no model).
iaplan_test(test_batch SOURCES test_batch.cpp DEPS iaplan::runs)
# Interrupt (SIGINT to the process group, SIGTERM), resume and a SIGKILLed worker, through the binary.
iaplan_test(test_resume_cli SOURCES test_resume_cli.cpp DEPS iaplan::common nlohmann_json::nlohmann_json
  LABELS sumo TIMEOUT 300)
# scripts/reproduce.sh --quick end to end: HDV data, teacher, calibration, closed-loop AV data, students,
# experiment, report (real SUMO and training on tiny data).
add_test(NAME reproduce_quick
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_reproduce.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/reproduce_quick)
set_tests_properties(reproduce_quick PROPERTIES TIMEOUT 900 LABELS sumo)
# The shipped models load, match their calibrations and give their recorded ADE on a fixed test set.
add_test(NAME shipped_models
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_shipped_models.sh $<TARGET_FILE:iaplan> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/shipped_models)
set_tests_properties(shipped_models PROPERTIES TIMEOUT 300 LABELS sumo)
# The NGSIM subset shipped in data/: present, licensed, the default of sim_to_real.sh, imports as documented.
add_test(NAME shipped_data
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_shipped_data.sh $<TARGET_FILE:iaplan> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/shipped_data)
set_tests_properties(shipped_data PROPERTIES TIMEOUT 120)
# scripts/slurm_reproduce.sh on a one-node Slurm the test brings up itself, against --local (skipped, 77,
# where Slurm is not installed).
add_test(NAME slurm_reproduce
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm_reproduce.sh ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/slurm_reproduce)
set_tests_properties(slurm_reproduce PROPERTIES TIMEOUT 1200 LABELS "sumo;slurm" SKIP_RETURN_CODE 77)
# scripts/calibrate_closed_loop.sh and `iaplan calibrate --logs` on configs/merge.yaml (real SUMO, headless).
add_test(NAME closed_loop_calibration
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_closed_loop_calibration.sh $<TARGET_FILE:iaplan> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/closed_loop_calibration)
set_tests_properties(closed_loop_calibration PROPERTIES TIMEOUT 300 LABELS sumo)
# iaplan counterfactual: bad input (exit 2 naming it) and a two-scene run (real SUMO, headless).
iaplan_test(test_counterfactual_cli SOURCES test_counterfactual_cli.cpp DEPS iaplan::common nlohmann_json::nlohmann_json
  LABELS sumo TIMEOUT 120)
# The shipped configuration's closed loop against its recorded metrics (tests/golden/; --record re-records).
add_test(NAME golden_default_experiment
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_golden_experiment.sh $<TARGET_FILE:iaplan> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/golden_default_experiment)
set_tests_properties(golden_default_experiment PROPERTIES TIMEOUT 300 LABELS sumo)
add_test(NAME golden_merge_experiment
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_golden_experiment.sh $<TARGET_FILE:iaplan> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/golden_merge_experiment)
set_tests_properties(golden_merge_experiment PROPERTIES TIMEOUT 300 LABELS sumo ENVIRONMENT IAPLAN_GOLDEN_CONFIG=merge)
# The braking fallback's quick return on the two shipped merge episodes that need it, and their failures without
# it (real SUMO, the shipped scene student).
add_test(NAME merge_abort_return
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_merge_abort_return.sh $<TARGET_FILE:iaplan> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/merge_abort_return)
set_tests_properties(merge_abort_return PROPERTIES TIMEOUT 120 LABELS sumo)
# 1 000 episodes of every shipped generating config, none failed (issue 19: the data set is what was asked).
add_test(NAME shipped_configs_generate
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_shipped_configs_generate.sh $<TARGET_FILE:iaplan> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/shipped_configs_generate)
set_tests_properties(shipped_configs_generate PROPERTIES TIMEOUT 900 LABELS sumo)
# The road generator: every road of the family rebuilds byte for byte and passes SUMO's checks; sumo-gui opens each
# of them; bad specs are refused naming file and key (docs/roads.md).
add_test(NAME make_road
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_make_road.sh ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/make_road)
set_tests_properties(make_road PROPERTIES TIMEOUT 180 LABELS sumo)
# The AV across a junction shorter than a metre (held-out road h04, docs/results.md "Held-out roads").
add_test(NAME junction_mapping
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_junction_mapping.sh $<TARGET_FILE:iaplan> ${PROJECT_SOURCE_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/junction_mapping)
set_tests_properties(junction_mapping PROPERTIES TIMEOUT 120 LABELS sumo)
