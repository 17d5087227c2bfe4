# geoposed::pipeline: the threads and queues that join drivers (or replay), fusion and
# the publishers. Estimators stay free of threads; this is where threads live.
add_library(geoposed_pipeline
  src/pacer.cpp
  src/fusion_stage.cpp
  src/replay_outputs.cpp
  src/replay.cpp
  src/pipeline_config.cpp
  src/live.cpp
  src/status.cpp
  src/slam_stage.cpp
  src/slam_feedback.cpp
  src/point_cloud_ply.cpp
  src/fusion_trace.cpp
  src/refine.cpp  # geoposed refine: the filter's priors, then slam::Refiner
)
add_library(geoposed::pipeline ALIAS geoposed_pipeline)
target_include_directories(geoposed_pipeline PUBLIC include)
target_link_libraries(geoposed_pipeline
  PUBLIC geoposed::core geoposed::nmea geoposed::fusion Threads::Threads
  PRIVATE geoposed::slam geoposed::images nlohmann_json::nlohmann_json fmt::fmt yaml-cpp)
