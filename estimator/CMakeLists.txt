# Floating-base state estimation (no DDS). Filled by the estimator issue.
add_library(toehold_estimator INTERFACE)
target_link_libraries(toehold_estimator INTERFACE toehold_model)
