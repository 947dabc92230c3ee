# Finds every third-party package; a missing one stops configuration with the Debian package to install.
# scripts/setup.sh installs all of them.
find_package(PkgConfig QUIET)

macro(iaplan_require found_var what debian_package)
  if(NOT ${found_var})
    message(FATAL_ERROR "iaplan: ${what} not found. Install the Debian package '${debian_package}' "
                        "(or run scripts/setup.sh, which installs everything iaplan needs).")
  endif()
endmacro()

find_package(Threads REQUIRED)

find_package(Eigen3 3.3 QUIET NO_MODULE)
iaplan_require(Eigen3_FOUND "Eigen3" "libeigen3-dev")

find_package(yaml-cpp QUIET)
iaplan_require(yaml-cpp_FOUND "yaml-cpp" "libyaml-cpp-dev")
if(NOT TARGET yaml-cpp::yaml-cpp)
  add_library(yaml-cpp::yaml-cpp INTERFACE IMPORTED)
  target_link_libraries(yaml-cpp::yaml-cpp INTERFACE yaml-cpp)
endif()

find_package(nlohmann_json 3 QUIET)
iaplan_require(nlohmann_json_FOUND "nlohmann_json" "nlohmann-json3-dev")

find_package(CLI11 QUIET)
iaplan_require(CLI11_FOUND "CLI11" "libcli11-dev")

if(NOT PKG_CONFIG_FOUND)
  message(FATAL_ERROR "iaplan: pkg-config not found. Install the Debian package 'pkg-config'.")
endif()
pkg_check_modules(IPOPT QUIET IMPORTED_TARGET ipopt)
iaplan_require(IPOPT_FOUND "Ipopt (pkg-config 'ipopt')" "coinor-libipopt-dev")
pkg_check_modules(NLOPT_CXX QUIET IMPORTED_TARGET nlopt_cxx)
if(NOT NLOPT_CXX_FOUND)
  pkg_check_modules(NLOPT_CXX QUIET IMPORTED_TARGET nlopt)
endif()
iaplan_require(NLOPT_CXX_FOUND "NLopt C++ (pkg-config 'nlopt_cxx')" "libnlopt-cxx-dev")

list(APPEND CMAKE_PREFIX_PATH /usr/share/sumo/cmake /usr/share/sumo)
find_package(SUMO QUIET)
iaplan_require(SUMO_FOUND "SUMO with libsumo (CMake config in /usr/share/sumo/cmake)" "sumo")
find_program(SUMO_BINARY sumo)
iaplan_require(SUMO_BINARY "the 'sumo' executable" "sumo")
find_program(NETCONVERT_BINARY netconvert)

find_package(ZLIB QUIET)  # the model file's CRC check inflates TorchScript entries (predict/model_archive.cpp)
iaplan_require(ZLIB_FOUND "zlib" "zlib1g-dev")

if(IAPLAN_WITH_TORCH OR IAPLAN_BUILD_FUZZERS)  # the model-file fuzzer links libtorch
  find_package(Torch QUIET)
  iaplan_require(Torch_FOUND "libtorch (find_package(Torch))" "libtorch-dev")
  find_package(BLAS QUIET)  # predict/fast_inference.cpp: Eigen's products on the BLAS libtorch links
  iaplan_require(BLAS_FOUND "BLAS (the one libtorch uses, OpenBLAS on Debian)" "libblas-dev")
endif()

if(IAPLAN_BUILD_TESTS)
  find_package(GTest QUIET)
  iaplan_require(GTest_FOUND "GoogleTest" "libgtest-dev")
endif()
if(IAPLAN_BUILD_BENCH)
  find_package(benchmark QUIET)
  iaplan_require(benchmark_FOUND "Google Benchmark" "libbenchmark-dev")
endif()
