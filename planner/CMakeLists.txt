# Walking state machine and trajectories (no DDS): model only.
add_library(toehold_planner STATIC src/planner.cpp src/trajectories.cpp src/state_machine.cpp src/footsteps.cpp)
target_include_directories(toehold_planner PUBLIC include)
target_link_libraries(toehold_planner PUBLIC toehold_model)
toehold_warnings(toehold_planner)

add_executable(planner_test test/planner_test.cpp test/trajectories_test.cpp test/state_machine_test.cpp test/footsteps_test.cpp)
target_link_libraries(planner_test PRIVATE toehold_planner GTest::gtest_main)
toehold_warnings(planner_test)
gtest_discover_tests(planner_test DISCOVERY_TIMEOUT 60)
