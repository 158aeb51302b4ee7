# DDS runtime: RAII wrappers, QoS profiles, waitset loop and shutdown signals.
add_library(toehold_dds STATIC dds/src/dds.cpp)
target_include_directories(toehold_dds PUBLIC dds/include)
target_link_libraries(toehold_dds PUBLIC CycloneDDS::ddsc Threads::Threads)
target_compile_definitions(toehold_dds PRIVATE TOEHOLD_CYCLONEDDS_CONFIG="${TOEHOLD_CYCLONEDDS_CONFIG}")
toehold_warnings(toehold_dds)

# What every service main shares: topic table, ServiceNode, logging.
add_library(toehold_service_common STATIC common/src/service.cpp common/src/plumbing.cpp common/src/scenario.cpp
            common/src/robot_messages.cpp common/src/robot_service.cpp)
target_include_directories(toehold_service_common PUBLIC common/include)
target_link_libraries(toehold_service_common PUBLIC toehold_dds toehold_idl toehold_plant spdlog::spdlog CLI11::CLI11
                      PRIVATE yaml-cpp)
target_compile_definitions(toehold_service_common PRIVATE TOEHOLD_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/deploy/scenarios")
toehold_warnings(toehold_service_common)

function(toehold_service exe src)
  add_executable(${exe} ${src})
  target_link_libraries(${exe} PRIVATE toehold_service_common ${ARGN})
  toehold_warnings(${exe})
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endfunction()

toehold_service(toehold-plant mains/plant_main.cpp)
toehold_service(toehold-estimator mains/estimator_main.cpp)
toehold_service(toehold-planner mains/planner_main.cpp)
toehold_service(toehold-controller mains/controller_main.cpp)
toehold_service(toehold-recorder mains/recorder_main.cpp)
toehold_service(toehold-bridge-mock mains/bridge_mock_main.cpp)

add_executable(services_test test/scenario_test.cpp test/robot_messages_test.cpp)
target_link_libraries(services_test PRIVATE toehold_service_common GTest::gtest_main)
toehold_warnings(services_test)
gtest_discover_tests(services_test DISCOVERY_TIMEOUT 60)
