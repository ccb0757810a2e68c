cmake_minimum_required(VERSION 3.25)
project(fmpc VERSION 0.1.0 DESCRIPTION "Flatness-based MPC for autonomous vehicles" LANGUAGES CXX)

option(FMPC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FMPC_BUILD_BENCH "Build the Google Benchmark binary fmpc_bench" ON)
option(FMPC_BUILD_APPS "Build the fmpc command-line tool" ON)
option(FMPC_WERROR "Treat warnings as errors on fmpc's own targets" ON)
# The Python package (python/, docs/python.md): on when pybind11 and the
# development files of Debian's /usr/bin/python3 are found.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the fmpc package is built for")
find_package(Python3 COMPONENTS Interpreter Development QUIET)
find_package(pybind11 CONFIG QUIET)
# Off under sanitizers: an ASan-instrumented extension cannot load into an
# uninstrumented interpreter.
if(Python3_FOUND AND pybind11_FOUND AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  set(fmpc_python_default ON)
else()
  set(fmpc_python_default OFF)
endif()
option(FMPC_BUILD_PYTHON "Build the Python package fmpc (pybind11)" ${fmpc_python_default})
# libFuzzer targets of every reader (tests/fuzz; clang only, e.g.
# CXX=clang++-14 cmake -B build-fuzz -DFMPC_FUZZ=ON; scripts/fuzz.sh does it).
# Everything is then built with coverage instrumentation, ASan and UBSan.
option(FMPC_FUZZ "Build the libFuzzer targets (clang; ASan + UBSan)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

include(GNUInstallDirs)
include(cmake/FmpcHelpers.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(tinyxml2 REQUIRED)  # GPX and lanelet path files (src/geometry)

# Where the shipped scenarios, vehicles and tracks live (source tree for a
# build, share/fmpc for an install), and where the shared test data sits.
set(FMPC_SOURCE_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR})
set(FMPC_SHARED_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared CACHE PATH "Folder holding data/ (test data sets)")

if(FMPC_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "FMPC_FUZZ=ON needs clang (CXX=clang++-14), not ${CMAKE_CXX_COMPILER_ID}")
  endif()
  # Our code and the fuzz targets instrumented; libFuzzer's main linked in
  # tests/fuzz only.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(src)

if(FMPC_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(FMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FMPC_BUILD_PYTHON)
  if(NOT pybind11_FOUND OR NOT Python3_FOUND)
    message(FATAL_ERROR "FMPC_BUILD_PYTHON needs pybind11-dev, python3-pybind11 and python3-dev")
  endif()
  add_subdirectory(python)
endif()
if(FMPC_FUZZ AND NOT FMPC_BUILD_TESTS)  # else tests/ adds it
  add_subdirectory(tests/fuzz)
endif()
if(FMPC_BUILD_BENCH)
  add_subdirectory(bench)
endif()

include(cmake/FmpcInstall.cmake)
