# The batch engine, which knows no model: the worker pool (tasks in child processes, progress, clean stop on
# SIGINT/SIGTERM), the run-directory bookkeeping that lets a stopped run resume (progress.json, parts), shards,
# and run_batch, which runs a caller's episodes with them and writes the manifest.
iaplan_library(runs
  SOURCES worker_pool.cpp resume.cpp batch.cpp
  DEPS iaplan::common iaplan::data nlohmann_json::nlohmann_json)
