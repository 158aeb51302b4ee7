# ODE world of the robot (no DDS). Filled by the plant issue.
add_library(toehold_plant INTERFACE)
target_link_libraries(toehold_plant INTERFACE toehold_model PkgConfig::ODE)
