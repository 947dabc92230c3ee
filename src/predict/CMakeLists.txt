# The learned predictor: the only stage that includes torch (kept out of the public headers).
iaplan_library(predict
  SOURCES config.cpp dataset.cpp metrics.cpp model.cpp model_archive.cpp transformer_predictor.cpp training.cpp checkpoint.cpp evaluation.cpp
    compare.cpp
  DEPS iaplan::common iaplan::config iaplan::data
  PRIVATE_DEPS ${TORCH_LIBRARIES} nlohmann_json::nlohmann_json ZLIB::ZLIB ${CMAKE_DL_LIBS})
