cmake_minimum_required(VERSION 3.25)
project(evtraj VERSION 0.1.0 LANGUAGES CXX)

# Options.
option(EVTRAJ_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(EVTRAJ_BUILD_TESTS "Build the GoogleTest suite" ON)
option(EVTRAJ_BUILD_BENCHMARKS "Build the Google Benchmark micro-benchmarks" ON)
option(EVTRAJ_BUILD_FUZZERS "Build libFuzzer targets (needs clang)" OFF)
# The LSTM and pixel model are vectorised by Eigen/the compiler; -march=native lets them use the
# machine's AVX2/AVX-512. Turn off to build binaries for another machine.
option(EVTRAJ_NATIVE "Optimise for the build machine (-march=native)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(CodeHash)

# Warnings for our own targets only (third-party headers are included as SYSTEM by their targets).
add_library(evtraj_warnings INTERFACE)
target_compile_options(evtraj_warnings INTERFACE -Wall -Wextra)
if(EVTRAJ_NATIVE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 reports false -Wmaybe-uninitialized inside its own avx512fintrin.h when Eigen code is
  # inlined with AVX-512 (GCC bug 105593, fixed in 13).
  target_compile_options(evtraj_warnings INTERFACE -Wno-maybe-uninitialized)
  if(EVTRAJ_SANITIZE)
    # With the sanitizers' instrumentation the same false positive surfaces as -Wuninitialized.
    target_compile_options(evtraj_warnings INTERFACE -Wno-uninitialized)
  endif()
endif()
if(EVTRAJ_NATIVE)
  add_compile_options(-march=native)
endif()
if(EVTRAJ_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Dependencies: all Debian 12 packages (scripts/install_deps.sh).
find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Bullet REQUIRED)
find_package(OpenCVNarrow REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMesa REQUIRED IMPORTED_TARGET osmesa)

# Where the read-only shared data (paper, golden vectors, recordings) sits relative to the checkout.
set(EVTRAJ_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH "Path to the shared data folder")

add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(emulator)
add_subdirectory(bench)
add_subdirectory(examples)

if(EVTRAJ_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
