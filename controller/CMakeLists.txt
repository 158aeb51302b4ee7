# Momentum-based controller, paper section IV (no DDS): model only.
add_library(toehold_controller STATIC src/controller.cpp src/support.cpp)
target_include_directories(toehold_controller PUBLIC include)
target_link_libraries(toehold_controller PUBLIC toehold_model)
toehold_warnings(toehold_controller)

add_executable(controller_test test/controller_test.cpp)
target_link_libraries(controller_test PRIVATE toehold_controller toehold_estimator toehold_allocation_counter GTest::gtest_main)
target_include_directories(controller_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/fixtures ${CMAKE_SOURCE_DIR}/plant/include)
toehold_warnings(controller_test)
gtest_discover_tests(controller_test DISCOVERY_TIMEOUT 60)
