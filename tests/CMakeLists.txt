# Fixtures shared by integration tests, and the tests themselves.
add_library(toehold_test_fixtures STATIC fixtures/child_process.cpp)
target_include_directories(toehold_test_fixtures PUBLIC fixtures)
target_link_libraries(toehold_test_fixtures PUBLIC toehold_model)
toehold_warnings(toehold_test_fixtures)

set(TOEHOLD_BIN_DIR "${CMAKE_BINARY_DIR}/bin")

# A test that starts processes talking DDS: own domain id, binaries and
# sources located through the environment.
function(toehold_mp_test name)
  toehold_next_domain(domain)
  add_test(NAME ${name} COMMAND ${ARGN})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "TOEHOLD_DOMAIN=${domain};TOEHOLD_BIN_DIR=${TOEHOLD_BIN_DIR};TOEHOLD_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
    LABELS multiprocess TIMEOUT 300)
endfunction()

add_executable(idl_roundtrip_peer integration/idl_roundtrip_peer.cpp)
target_link_libraries(idl_roundtrip_peer PRIVATE toehold_service_common)
add_executable(idl_roundtrip_test integration/idl_roundtrip_test.cpp)
target_link_libraries(idl_roundtrip_test PRIVATE toehold_service_common toehold_robot_service toehold_test_fixtures GTest::gtest_main)
foreach(t idl_roundtrip_peer idl_roundtrip_test)
  toehold_warnings(${t})
  set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TOEHOLD_BIN_DIR})
endforeach()

toehold_mp_test(idl_roundtrip ${TOEHOLD_BIN_DIR}/idl_roundtrip_test)
find_program(PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
toehold_mp_test(dds_runtime ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_runtime.py)
toehold_mp_test(launcher ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_launch.py)

# A gtest binary whose cases each run as their own CTest test, with their own
# DDS domain, so they run in parallel without hearing each other.
function(toehold_mp_gtest target)
  foreach(case ${ARGN})
    string(REPLACE "." "_" name "${target}_${case}")
    toehold_mp_test(${name} ${TOEHOLD_BIN_DIR}/${target} --gtest_filter=${case})
  endforeach()
endfunction()

# toehold-fuzz: an outsider built from idl/ only (toehold_idl: the idlc output and Cyclone's C API, no
# Toehold library) that publishes random and boundary samples on every input topic of a running stack.
add_executable(toehold-fuzz fuzz/toehold_fuzz.cpp)
target_link_libraries(toehold-fuzz PRIVATE toehold_idl)
target_compile_definitions(toehold-fuzz PRIVATE TOEHOLD_CYCLONEDDS_CONFIG="${TOEHOLD_CYCLONEDDS_CONFIG}")
toehold_warnings(toehold-fuzz)
set_target_properties(toehold-fuzz PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TOEHOLD_BIN_DIR})
# toehold-intruder: the same kind of outsider, reading robot_state and writing joint_command (DDS Security's tests).
add_executable(toehold-intruder fuzz/toehold_intruder.cpp)
target_link_libraries(toehold-intruder PRIVATE toehold_idl)
target_compile_definitions(toehold-intruder PRIVATE TOEHOLD_CYCLONEDDS_CONFIG="${TOEHOLD_CYCLONEDDS_CONFIG}")
toehold_warnings(toehold-intruder)
set_target_properties(toehold-intruder PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TOEHOLD_BIN_DIR})
# The stand stack under it (lockstep, recorded): no crash, no NaN out, the robot stands as it does unfuzzed.
# DDS Security: the secure stack walks walk_flat as the plain one does; intruders without its CA's
# credentials, or with permissions that lack the topics, neither read nor command.
toehold_mp_test(secure_walk ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_secure.py Walk)
set_tests_properties(secure_walk PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 300)
# Two hosts: two network namespaces joined by a veth pair (made and removed by the test), plant and
# recorder in one, the control services in the other; skipped (77) where ip netns is not permitted.
foreach(case Stand StandSecure)
  toehold_mp_test(multihost_${case} ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_multihost.py ${case})
  set_tests_properties(multihost_${case} PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 300 SKIP_RETURN_CODE 77)
endforeach()
toehold_mp_test(fuzz_stand ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_fuzz.py Stand)
set_tests_properties(fuzz_stand PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 300)

add_executable(toehold-test-controller integration/test_controller.cpp)
target_link_libraries(toehold-test-controller PRIVATE toehold_service_common toehold_robot_service toehold_test_fixtures nlohmann_json::nlohmann_json)
add_executable(plant_service_test integration/plant_service_test.cpp)
target_link_libraries(plant_service_test PRIVATE toehold_service_common toehold_robot_service toehold_test_fixtures nlohmann_json::nlohmann_json GTest::gtest_main)
foreach(t toehold-test-controller plant_service_test)
  toehold_warnings(${t})
  set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TOEHOLD_BIN_DIR})
endforeach()
toehold_mp_gtest(plant_service_test
  PlantService.StandsTwoSecondsUnderGravityCompensationOverDds
  PlantService.LockstepRerunsGiveByteIdenticalRobotStateStreams
  PlantService.RefusesEveryMalformedCommandAndKeepsRunning
  PlantService.RealtimeWatchdogGoesSafeWhenCommandsStop
  PlantService.RealtimeRefusesOldCommandsAndRearmsAfterAStreak
  PlantService.PerturbationTopicPushesTheRobot
  BridgeMock.EmitsEveryFaultItOffers
  BridgeMock.LockstepWatchdogGoesSafeWhenCommandsStop
  BridgeMock.AWatchdogsSafeModeHoldsUntilTheOperatorResumes
  BridgeMock.ARestartedBridgeHoldsDampingUntilTheOperatorResumes)

add_executable(recorder_test integration/recorder_test.cpp)
target_link_libraries(recorder_test PRIVATE toehold_service_common toehold_robot_service toehold_test_fixtures nlohmann_json::nlohmann_json GTest::gtest_main)
toehold_warnings(recorder_test)
set_target_properties(recorder_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TOEHOLD_BIN_DIR})
toehold_mp_gtest(recorder_test
  Recorder.EverySampleIsRecordedByteIdenticalInOrder
  Recorder.TheMcapEcosystemsReadersDecodeEveryMessage
  Recorder.AfterSigkillTheFileIsReadableUpToTheLastChunk
  Recorder.StoresTheScenarioItIsGivenAsMetadata
  Recorder.ClosesChunksOnATimerAndSyncsTheFile
  Bag.PlaysARecordingBackWithItsSourceTimestamps
  Bag.SlicesAndExports
  Bag.CorruptOrTruncatedFilesGiveAClearErrorWithTheOffset)

# The recorder decoupled from the stack it records (issue 13): the stand stack in lockstep goes on at its
# pace and runs to its end while the recorder is stopped (SIGSTOP), slow (--write-delay-us), on a full disk
# (a small tmpfs, else RLIMIT_FSIZE) or killed; what it dropped is counted, reported and recorded.
foreach(case Stalled Slow DiskFull Killed)
  toehold_mp_test(recorder_stack_${case} ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_recorder_stack.py ${case})
  set_tests_properties(recorder_stack_${case} PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 300)
endforeach()

add_executable(recorder-bench bench/recorder_bench.cpp)
target_link_libraries(recorder-bench PRIVATE toehold_service_common toehold_robot_service toehold_test_fixtures nlohmann_json::nlohmann_json)
target_compile_definitions(recorder-bench PRIVATE TOEHOLD_BIN_DIR_DEFAULT="${TOEHOLD_BIN_DIR}")
toehold_warnings(recorder-bench)
set_target_properties(recorder-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TOEHOLD_BIN_DIR})

add_executable(stack_test integration/stack_test.cpp)
target_link_libraries(stack_test PRIVATE toehold_service_common toehold_robot_service toehold_test_fixtures GTest::gtest_main)
toehold_warnings(stack_test)
set_target_properties(stack_test PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TOEHOLD_BIN_DIR})
toehold_mp_gtest(stack_test Stack.StandsAndSettlesFromInitialErrors Stack.SurvivesPushesAtThePelvis
  Stack.FaultySensorsMakeTheControllerDamp)
# Whole stacks: never beside another (recorder_stack_Slow measures the chain's pace; beside this
# stack on two cores it ran at 115 ticks/s, under its 167 bound, in a CI run of 2026-12-21).
foreach(case StandsAndSettlesFromInitialErrors SurvivesPushesAtThePelvis FaultySensorsMakeTheControllerDamp)
  set_tests_properties(stack_test_Stack_${case} PROPERTIES RESOURCE_LOCK toehold_stack)
endforeach()

add_executable(controller-bench bench/controller_bench.cpp)
target_link_libraries(controller-bench PRIVATE toehold_controller toehold_estimator toehold_plant toehold_test_fixtures
                      nlohmann_json::nlohmann_json CLI11::CLI11)
toehold_warnings(controller-bench)
set_target_properties(controller-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${TOEHOLD_BIN_DIR})

# The stack walking, end to end (launch -> recording -> deploy/analyze): one
# stack at a time (each is a chain of six processes on these two cores).
foreach(case WalkFlat WalkPlan StairsPaper StairsNoise StairsMismatch StairsPush StairsSteep StairsLowClimbs StairsLong WalkPush)
  toehold_mp_test(walking_${case} ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_walking.py ${case})
  set_tests_properties(walking_${case} PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 600)
endforeach()
# The gait off its tuned point (other step lengths, swing times, staircases, the paper's ground model), on toehold-sim.
foreach(case Flat FlatLimits Stairs PaperGround Elsewhere FarFromTheOrigin)
  toehold_mp_test(gait_envelope_${case} ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_gait_envelope.py ${case})
  set_tests_properties(gait_envelope_${case} PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 600)
endforeach()
# A controller, or a plant, killed mid-run and started again by deploy/launch: the chain resumes or follows (issue 13).
foreach(case Estimator Planner PlannerOnStairs Controller Plant Bridge)
  toehold_mp_test(restart_${case} ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_restart.py ${case})
  set_tests_properties(restart_${case} PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 300)
endforeach()
# deploy/analysis/leg_clearance.py (the legs' margin to the stairs from a recording) against the plant's collisions.
toehold_mp_test(leg_clearance ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_leg_clearance.py Plant)
set_tests_properties(leg_clearance PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 300)
# The estimator's contact anchors after a lift (EstimatorConfig::flicker_time) against ground truth, on the paper's stairs.
toehold_mp_test(estimator_anchors ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_estimator_anchors.py Stairs)
set_tests_properties(estimator_anchors PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 300)
# The tree is formatted as .clang-format says (STYLE.md): every tracked C++ file, Debian's clang-format.
find_program(CLANG_FORMAT clang-format REQUIRED)
add_test(NAME format_check COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/format_check.py ${CLANG_FORMAT}
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
# The robot seam: only the simulation links a physics engine (a real-robot bridge builds without ODE).
find_program(READELF readelf REQUIRED)
add_test(NAME link_check COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/link_check.py ${READELF}
         ${CMAKE_BINARY_DIR}/bin)
# deploy/bench --quick: every benchmark runs and writes every key (no budget asserted).
toehold_mp_test(bench_quick ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_bench.py Quick)
set_tests_properties(bench_quick PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 600)
# toehold-sim (one process, no DDS) against the DDS stack: the same run.
foreach(case StairsPaperPipeline)
  toehold_mp_test(sim_matches_stack_${case} ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_sim.py ${case})
  set_tests_properties(sim_matches_stack_${case} PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 600)
endforeach()
# toehold-bag view: the replay page in Debian's headless Chromium (its state against the recording, a
# screenshot), and --live over the Foxglove WebSocket protocol while the stack climbs the paper's stairs.
toehold_mp_test(view_replay_browser ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_view.py replay)
toehold_mp_test(view_live_websocket ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/integration/test_view.py live)
set_tests_properties(view_live_websocket PROPERTIES RESOURCE_LOCK toehold_stack TIMEOUT 600)
