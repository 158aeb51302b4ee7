# Floating-base state estimation (no DDS): model only.
add_library(toehold_estimator STATIC src/estimator.cpp)
target_include_directories(toehold_estimator PUBLIC include)
target_link_libraries(toehold_estimator PUBLIC toehold_model)
toehold_warnings(toehold_estimator)
