# The robot seam's and the plant's plain types (headers only, no ODE): what
# the wire conversions and scenario files need without the simulation.
add_library(toehold_plant_types INTERFACE)
target_include_directories(toehold_plant_types INTERFACE include)
target_link_libraries(toehold_plant_types INTERFACE toehold_model)

# ODE world of the robot (no DDS): model and ODE only.
add_library(toehold_plant STATIC src/ode_plant.cpp)
target_link_libraries(toehold_plant PUBLIC toehold_plant_types PRIVATE PkgConfig::ODE)
toehold_warnings(toehold_plant)

# The mock robot behind the seam (no physics engine): what toehold-bridge-mock
# drives, as a hardware bridge would drive its robot.
add_library(toehold_mock_robot STATIC src/mock_robot.cpp)
target_link_libraries(toehold_mock_robot PUBLIC toehold_plant_types)
toehold_warnings(toehold_mock_robot)

add_executable(plant_test test/plant_test.cpp)
target_link_libraries(plant_test PRIVATE toehold_plant toehold_mock_robot toehold_estimator GTest::gtest_main)
target_include_directories(plant_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/fixtures)
toehold_warnings(plant_test)
gtest_discover_tests(plant_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

add_executable(plant-bench bench/plant_bench.cpp)
target_link_libraries(plant-bench PRIVATE toehold_plant toehold_estimator benchmark::benchmark)
target_include_directories(plant-bench PRIVATE ${CMAKE_SOURCE_DIR}/tests/fixtures)
set_target_properties(plant-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
toehold_warnings(plant-bench)
