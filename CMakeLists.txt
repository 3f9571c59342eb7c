# Articula: structured-light capture of talking faces, reconstruction and
# speech-driven re-animation. One CMake library per module; the link lists are
# the dependency graph of docs/DESIGN (pipeline never links daemon or drivers).
cmake_minimum_required(VERSION 3.25)
project(articula VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
add_compile_options(-Wall -Wextra)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
find_package(OpenCVParts REQUIRED)           # cmake/FindOpenCVParts.cmake
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(Protobuf REQUIRED)
find_package(Threads REQUIRED)

# Test material lives beside the repository, never inside it.
set(ARTICULA_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH
    "Directory with shared test data (data/slstudio, data/speech)")

enable_testing()
add_subdirectory(proto)
add_subdirectory(pipeline)
add_subdirectory(drivers)
add_subdirectory(daemon)
add_subdirectory(clients)
add_subdirectory(tests)
add_subdirectory(bench)
