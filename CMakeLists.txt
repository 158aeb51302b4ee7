cmake_minimum_required(VERSION 3.22)
project(toehold C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# "Release with asserts": optimised, but assert() stays on (deploy/test uses it).
set(CMAKE_CXX_FLAGS_RELEASE "-O2" CACHE STRING "" FORCE)
set(CMAKE_C_FLAGS_RELEASE "-O2" CACHE STRING "" FORCE)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(TOEHOLD_WERROR "Treat warnings as errors (CI builds)" OFF)
set(TOEHOLD_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wconversion-null)
if(TOEHOLD_WERROR)
  list(APPEND TOEHOLD_WARNINGS -Werror)
endif()

# Applies the project's warning set to one of its own targets (generated code is exempt).
function(toehold_warnings target)
  target_compile_options(${target} PRIVATE $<$<COMPILE_LANGUAGE:CXX>:${TOEHOLD_WARNINGS}>)
endfunction()

find_package(CycloneDDS REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)
find_package(CLI11 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)

enable_testing()
include(GoogleTest)

# Multi-process tests each get their own DDS domain id so `ctest -j` can run
# them side by side on loopback without hearing each other.
set_property(GLOBAL PROPERTY TOEHOLD_NEXT_DOMAIN 10)
function(toehold_next_domain out)
  get_property(d GLOBAL PROPERTY TOEHOLD_NEXT_DOMAIN)
  math(EXPR n "${d} + 1")
  set_property(GLOBAL PROPERTY TOEHOLD_NEXT_DOMAIN ${n})
  set(${out} ${d} PARENT_SCOPE)
endfunction()

set(TOEHOLD_CYCLONEDDS_CONFIG "${CMAKE_SOURCE_DIR}/deploy/cyclonedds/loopback.xml")

# Heap-allocation counter for "no allocation per tick" tests (interposes
# malloc; an object library so the definitions always link).
add_library(toehold_allocation_counter OBJECT tests/fixtures/allocation_counter.cpp)
target_include_directories(toehold_allocation_counter PUBLIC tests/fixtures)

add_subdirectory(idl)
add_subdirectory(model)
add_subdirectory(plant)
add_subdirectory(estimator)
add_subdirectory(planner)
add_subdirectory(controller)
add_subdirectory(services)
add_subdirectory(deploy)
add_subdirectory(tests)
