# DDS runtime: RAII wrappers, QoS profiles, waitset loop and shutdown signals.
add_library(toehold_dds STATIC dds/src/dds.cpp)
target_include_directories(toehold_dds PUBLIC dds/include)
target_link_libraries(toehold_dds PUBLIC CycloneDDS::ddsc Threads::Threads)
target_compile_definitions(toehold_dds PRIVATE TOEHOLD_CYCLONEDDS_CONFIG="${TOEHOLD_CYCLONEDDS_CONFIG}"
  TOEHOLD_CYCLONEDDS_MULTIHOST_CONFIG="${CMAKE_SOURCE_DIR}/deploy/cyclonedds/multihost.xml")
toehold_warnings(toehold_dds)

# MCAP writer/reader from the specification (no DDS).
add_library(toehold_mcap STATIC mcap/src/mcap.cpp)
target_include_directories(toehold_mcap PUBLIC mcap/include)
target_link_libraries(toehold_mcap PRIVATE PkgConfig::ZSTD ZLIB::ZLIB)
toehold_warnings(toehold_mcap)

# The IDL text, compiled in for recordings' schemas (re-configured when it changes).
file(READ ${TOEHOLD_IDL_FILE} TOEHOLD_IDL_TEXT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${TOEHOLD_IDL_FILE})
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/generated/toehold_idl_text.hpp
  "// Generated from idl/toehold.idl by CMake.\n#pragma once\ninline constexpr const char* kToeholdIdlText = R\"TOEHOLDIDL(${TOEHOLD_IDL_TEXT})TOEHOLDIDL\";\n")

# Wire conversions, checks and the services' per-sample steps, scenario
# files, schemas and recordings: no ODE (the estimator, planner and
# controller binaries do not link the simulation) and no DDS entities (the
# topic table's QoS profile names come from toehold_dds).
add_library(toehold_service_core STATIC common/src/scenario.cpp common/src/robot_messages.cpp
            common/src/idl_schema.cpp common/src/stack_messages.cpp common/src/stack_steps.cpp
            common/src/recording.cpp recorder/scenario_record.cpp)
target_include_directories(toehold_service_core PUBLIC common/include PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# OpenSSL's libcrypto: the SHA-256 of the URDF a recording names (scenario_record.cpp).
find_package(OpenSSL REQUIRED)
target_link_libraries(toehold_service_core PRIVATE OpenSSL::Crypto)
target_link_libraries(toehold_service_core PUBLIC toehold_idl toehold_dds toehold_plant_types toehold_estimator toehold_planner
                      toehold_controller toehold_mcap spdlog::spdlog PRIVATE yaml-cpp)
target_compile_definitions(toehold_service_core PRIVATE TOEHOLD_SCENARIO_DIR="${CMAKE_SOURCE_DIR}/deploy/scenarios")
toehold_warnings(toehold_service_core)

# What every service main shares: ServiceNode (participant, status, waitset
# loop), logging, the recorder.
add_library(toehold_service_common STATIC common/src/service.cpp recorder/recorder.cpp)
target_link_libraries(toehold_service_common PUBLIC toehold_service_core CLI11::CLI11)
toehold_warnings(toehold_service_common)

# The robot side of the seam over DDS (toehold-plant, toehold-bridge-mock):
# the robot behind plant::RobotInterface (and plant::SimulationInterface when
# it is a simulation), so a bridge links no physics engine.
add_library(toehold_robot_service STATIC common/src/robot_service.cpp)
target_link_libraries(toehold_robot_service PUBLIC toehold_service_common)
toehold_warnings(toehold_robot_service)

function(toehold_service exe src)
  add_executable(${exe} ${src})
  target_link_libraries(${exe} PRIVATE toehold_service_common ${ARGN})
  toehold_warnings(${exe})
  set_target_properties(${exe} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endfunction()

toehold_service(toehold-plant mains/plant_main.cpp toehold_robot_service toehold_plant)
toehold_service(toehold-estimator mains/estimator_main.cpp)
toehold_service(toehold-planner mains/planner_main.cpp)
toehold_service(toehold-operator mains/operator_main.cpp)
toehold_service(toehold-controller mains/controller_main.cpp)
toehold_service(toehold-recorder mains/recorder_main.cpp)
toehold_service(toehold-bridge-mock mains/bridge_mock_main.cpp toehold_robot_service toehold_mock_robot)
toehold_service(toehold-bag mains/bag_main.cpp nlohmann_json::nlohmann_json)
# `toehold-bag view`: the page is bundled by Node.js from deploy/tools (deploy/deps installs it there).
# --live: Boost.Beast (HTTP and WebSocket; header-only) serves it.
find_package(Boost 1.70 REQUIRED)
target_sources(toehold-bag PRIVATE mains/bag_view.cpp mains/bag_live.cpp)
target_link_libraries(toehold-bag PRIVATE Boost::boost)
target_compile_definitions(toehold-bag PRIVATE TOEHOLD_TOOLS_DIR="${CMAKE_SOURCE_DIR}/deploy/tools")

# The closed loop in one process (no DDS transport): the services' library steps in a loop.
add_library(toehold_sim STATIC sim/sim.cpp)
target_link_libraries(toehold_sim PUBLIC toehold_service_core toehold_plant)
toehold_warnings(toehold_sim)
toehold_service(toehold-sim mains/sim_main.cpp toehold_sim nlohmann_json::nlohmann_json)

add_executable(services_test test/scenario_test.cpp test/robot_messages_test.cpp test/mcap_test.cpp
                             test/idl_schema_test.cpp test/tick_buffer_test.cpp test/stack_steps_test.cpp
                             test/scenario_record_test.cpp)
target_link_libraries(services_test PRIVATE toehold_service_common toehold_sim toehold_robot_service GTest::gtest_main)
target_include_directories(services_test PRIVATE ${CMAKE_SOURCE_DIR}/tests/fixtures)
toehold_warnings(services_test)
gtest_discover_tests(services_test DISCOVERY_TIMEOUT 60)

