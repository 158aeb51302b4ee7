# Walking state machine and trajectories (no DDS). Filled by the walking issue.
add_library(toehold_planner INTERFACE)
target_link_libraries(toehold_planner INTERFACE toehold_model)
