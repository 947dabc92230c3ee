iaplan_library(data
  SOURCES episode_csv.cpp run_output.cpp dataset.cpp ngsim.cpp ngsim_tracks.cpp ngsim_reader.cpp record.cpp prediction_log.cpp
  DEPS iaplan::common nlohmann_json::nlohmann_json)
