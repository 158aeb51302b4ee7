# Momentum-based controller (no DDS). Filled by the controller issue.
add_library(toehold_controller INTERFACE)
target_link_libraries(toehold_controller INTERFACE toehold_model)
