cmake_minimum_required(VERSION 3.25)
project(isocorr VERSION 0.1.0 DESCRIPTION "Sparse isometric shape correspondence" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

find_program(ISOCORR_CCACHE ccache)
if(ISOCORR_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${ISOCORR_CCACHE})
endif()

option(ISOCORR_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(ISOCORR_SANITIZE "Build with AddressSanitizer and UBSan" OFF)

# Warnings are attached per target through this interface library, never globally.
add_library(isocorr_warnings INTERFACE)
target_compile_options(isocorr_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion)
if(ISOCORR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 CONFIG REQUIRED)
find_package(OpenMesh CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(PNG REQUIRED)

add_subdirectory(core)
add_subdirectory(client)
add_subdirectory(bench)

if(ISOCORR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
