# Robot model and rigid-body dynamics (no DDS): Eigen and urdfdom only.
add_library(toehold_model STATIC src/model.cpp src/spatial.cpp src/algorithms.cpp src/collision.cpp
                         src/polygon.cpp)
target_include_directories(toehold_model PUBLIC include)
# Eigen's internal bounds asserts cost 3-4x in the dynamics; the project's own
# asserts stay on ("Release with asserts").
target_compile_definitions(toehold_model PUBLIC EIGEN_NO_DEBUG)
target_link_libraries(toehold_model PUBLIC Eigen3::Eigen PRIVATE urdfdom::urdfdom_model)
target_compile_definitions(toehold_model PUBLIC TOEHOLD_URDF_PATH="${CMAKE_CURRENT_SOURCE_DIR}/urdf/toehold.urdf")
toehold_warnings(toehold_model)

add_executable(model_test test/model_test.cpp test/dynamics_test.cpp test/allocation_test.cpp
                          test/stair_feasibility_test.cpp test/polygon_test.cpp)
target_link_libraries(model_test PRIVATE toehold_model toehold_allocation_counter GTest::gtest_main)
target_compile_definitions(model_test PRIVATE TOEHOLD_MODEL_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/test/data")
toehold_warnings(model_test)
gtest_discover_tests(model_test DISCOVERY_TIMEOUT 60)

add_executable(model-bench bench/model_bench.cpp)
target_link_libraries(model-bench PRIVATE toehold_model benchmark::benchmark)
set_target_properties(model-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
toehold_warnings(model-bench)
