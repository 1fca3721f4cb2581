apace_library(planner SOURCES src/planning_world.cpp src/trajectory.cpp src/position_pipeline.cpp
  src/plan_stages.cpp src/pag_planner.cpp src/apace_planner.cpp src/knot_perception.cpp src/yaw_covisibility_term.cpp
  src/paw_planner.cpp src/perception_metrics.cpp src/planner_factory.cpp src/planner_config.cpp src/planning_cloud.cpp src/warning_kinds.cpp
  DEPS apace::frontend apace::position_opt apace::perception_cost apace::yaw apace::visibility apace::features
       apace::scenario apace::map apace::bspline apace::core)
