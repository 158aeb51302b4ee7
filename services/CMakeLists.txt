# DDS runtime: RAII wrappers, QoS profiles, waitset loop and shutdown signals.
add_library(toehold_dds STATIC dds/src/dds.cpp)
target_include_directories(toehold_dds PUBLIC dds/include)
target_link_libraries(toehold_dds PUBLIC CycloneDDS::ddsc Threads::Threads)
target_compile_definitions(toehold_dds PRIVATE TOEHOLD_CYCLONEDDS_CONFIG="${TOEHOLD_CYCLONEDDS_CONFIG}")
toehold_warnings(toehold_dds)

# What every service main shares: topic table, ServiceNode, logging.
add_library(toehold_service_common STATIC common/src/service.cpp common/src/plumbing.cpp)
target_include_directories(toehold_service_common PUBLIC common/include)
target_link_libraries(toehold_service_common PUBLIC toehold_dds toehold_idl spdlog::spdlog CLI11::CLI11)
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
