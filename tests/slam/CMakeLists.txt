# slam-system: VisualSlam on rendered sessions (simulated through the geoposed binary),
# its map and keyframe policy.
geoposed_test(slam_system_tests SOURCES visual_slam_test.cpp keyframe_policy_test.cpp
  LIBS geoposed::slam geoposed::images geoposed::core)
