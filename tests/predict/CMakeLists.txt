# Data, metrics and NGSIM tests need no torch; model, file and training tests use the private model header.
iaplan_test(test_predict_data SOURCES test_dataset.cpp test_metrics.cpp test_compare.cpp DEPS iaplan::predict TIMEOUT 60)
iaplan_test(test_predict_model SOURCES test_model.cpp test_model_file.cpp test_training.cpp test_fast_inference.cpp
            test_student_options.cpp test_pairwise_golden.cpp
            DEPS iaplan::predict ${TORCH_LIBRARIES} Eigen3::Eigen nlohmann_json::nlohmann_json TIMEOUT 120)
iaplan_test(test_predict_cli SOURCES test_cli.cpp DEPS iaplan::predict nlohmann_json::nlohmann_json TIMEOUT 300)
