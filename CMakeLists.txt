cmake_minimum_required(VERSION 3.18)
project(evohum LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(EVOHUM_BUILD_TESTS "Build the GoogleTest suite (ctest)" ON)
option(EVOHUM_BUILD_PYTHON "Build the pybind11 module evohum._core" ON)

# --- System dependencies (Debian packages), each failure names the package ---------
find_package(PkgConfig)
if(NOT PkgConfig_FOUND)
  message(FATAL_ERROR "pkg-config not found: install the Debian package 'pkg-config'")
endif()
pkg_check_modules(ODE IMPORTED_TARGET ode)
if(NOT ODE_FOUND)
  message(FATAL_ERROR "ODE not found: install the Debian package 'libode-dev'")
endif()
find_package(Eigen3 3.3 NO_MODULE QUIET)
if(NOT Eigen3_FOUND)
  message(FATAL_ERROR "Eigen3 not found: install the Debian package 'libeigen3-dev'")
endif()
find_package(urdfdom QUIET)
if(NOT urdfdom_FOUND)
  message(FATAL_ERROR "urdfdom not found: install the Debian package 'liburdfdom-dev'")
endif()

# evohum's results assume ODE in double precision (Debian's build is); refuse anything else.
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_INCLUDES ${ODE_INCLUDE_DIRS})
set(CMAKE_REQUIRED_FLAGS ${ODE_CFLAGS_OTHER})
check_cxx_source_compiles("
#include <ode/ode.h>
#if !defined(dDOUBLE)
#error single precision
#endif
int main() { return 0; }" EVOHUM_ODE_IS_DOUBLE)
if(NOT EVOHUM_ODE_IS_DOUBLE)
  message(FATAL_ERROR "ODE is built in single precision; evohum needs double precision "
                      "(Debian's 'libode-dev' is double)")
endif()

# --- The physics core: a plain static library, shared by the module and the tests ---
add_library(evohum_core STATIC
  cpp/model.cpp
  cpp/decoder.cpp
  cpp/world.cpp
  cpp/world_contacts.cpp
  cpp/world_torques.cpp
  cpp/episode.cpp
  cpp/prefix_cache.cpp
  cpp/ode_errors.cpp)
target_include_directories(evohum_core PUBLIC cpp)
target_link_libraries(evohum_core PUBLIC PkgConfig::ODE Eigen3::Eigen urdfdom::urdfdom_model)
target_compile_options(evohum_core PRIVATE -Wall -Wextra)

if(EVOHUM_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core MODULE cpp/bindings.cpp)
  target_link_libraries(_core PRIVATE evohum_core)
  install(TARGETS _core DESTINATION evohum)
endif()

if(EVOHUM_BUILD_TESTS)
  find_package(GTest QUIET)
  if(NOT GTest_FOUND)
    message(FATAL_ERROR "GoogleTest not found: install the Debian package 'libgtest-dev' "
                        "(or configure with -DEVOHUM_BUILD_TESTS=OFF)")
  endif()
  enable_testing()
  add_executable(evohum_tests
    tests/cpp/test_decoder.cpp
    tests/cpp/test_model.cpp
    tests/cpp/test_physics.cpp
    tests/cpp/test_high_gain.cpp
    tests/cpp/test_servo_v3.cpp
    tests/cpp/test_props.cpp)
  target_link_libraries(evohum_tests PRIVATE evohum_core GTest::gtest_main)
  target_compile_definitions(evohum_tests PRIVATE
    EVOHUM_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/models"
    EVOHUM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/tests/cpp/data")
  include(GoogleTest)
  gtest_discover_tests(evohum_tests DISCOVERY_TIMEOUT 60)
endif()

# The packaged robot models travel inside the Python package (evohum/models).
if(EVOHUM_BUILD_PYTHON)
  install(DIRECTORY models/ DESTINATION evohum/models FILES_MATCHING PATTERN "*.urdf" PATTERN "*.json" PATTERN "*.md")
endif()
