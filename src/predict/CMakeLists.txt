# The learned predictor: the only stage that includes torch (kept out of the public headers).
iaplan_library(predict
  SOURCES config.cpp dataset.cpp metrics.cpp model.cpp model_archive.cpp transformer_predictor.cpp training.cpp recipe.cpp phase_loss.cpp checkpoint.cpp evaluation.cpp
    compare.cpp fast_inference.cpp
  DEPS iaplan::common iaplan::config iaplan::data
  PRIVATE_DEPS ${TORCH_LIBRARIES} Eigen3::Eigen nlohmann_json::nlohmann_json ZLIB::ZLIB ${CMAKE_DL_LIBS})
# The Eigen inference path's matrix products go to the BLAS libtorch already uses (OpenBLAS on Debian, with
# kernels chosen for the CPU at run time; the project itself is built for SSE2). Only that file sees the
# define, so no other Eigen code in the build changes.
set_source_files_properties(fast_inference.cpp PROPERTIES COMPILE_DEFINITIONS EIGEN_USE_BLAS)
target_link_libraries(iaplan_predict PRIVATE BLAS::BLAS)
