# Walking state machine and trajectories (no DDS): model only.
add_library(toehold_planner STATIC src/planner.cpp)
target_include_directories(toehold_planner PUBLIC include)
target_link_libraries(toehold_planner PUBLIC toehold_model)
toehold_warnings(toehold_planner)
