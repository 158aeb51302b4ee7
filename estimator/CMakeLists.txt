# Floating-base state estimation (no DDS): model only.
add_library(toehold_estimator STATIC src/estimator.cpp)
target_include_directories(toehold_estimator PUBLIC include)
target_link_libraries(toehold_estimator PUBLIC toehold_model)
toehold_warnings(toehold_estimator)

add_executable(estimator_test test/estimator_test.cpp)
target_link_libraries(estimator_test PRIVATE toehold_estimator toehold_plant GTest::gtest_main)
target_include_directories(estimator_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/fixtures)
toehold_warnings(estimator_test)
gtest_discover_tests(estimator_test DISCOVERY_TIMEOUT 60)
