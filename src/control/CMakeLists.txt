iaplan_library(control
  SOURCES condensed_qp.cpp dense_qp_solver.cpp ipopt_qp_solver.cpp mpc.cpp weight_search.cpp
  DEPS iaplan::vehicle Eigen3::Eigen
  PRIVATE_DEPS iaplan::config PkgConfig::IPOPT PkgConfig::NLOPT_CXX Threads::Threads)
