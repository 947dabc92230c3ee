# The batch engine's model-free parts: the worker pool (tasks in child processes, progress, clean stop on
# SIGINT/SIGTERM) and the run-directory bookkeeping that lets a stopped run resume (progress.json, parts).
iaplan_library(runs
  SOURCES worker_pool.cpp resume.cpp
  DEPS iaplan::common iaplan::data nlohmann_json::nlohmann_json)
