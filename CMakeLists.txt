# emonav: emotion-aware social robot navigation. The C++ core (library `emonav`), its Python
# extension `emonav._core` (built by scikit-build-core for `pip install .`), GoogleTest tests
# run by ctest, and C++ examples and benchmarks that double as smoke tests.
cmake_minimum_required(VERSION 3.18)

# One version for C++ and Python: read from version.hpp (pyproject reads the same line).
file(STRINGS cpp/include/emonav/version.hpp _emonav_version_line REGEX "kVersion = ")
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" EMONAV_VERSION "${_emonav_version_line}")
project(emonav VERSION ${EMONAV_VERSION} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(EMONAV_WERROR "Treat compiler warnings as errors" OFF)
if(DEFINED SKBUILD)  # set by scikit-build-core during `pip install`
  set(_emonav_python_default ON)
else()
  set(_emonav_python_default OFF)
endif()
option(EMONAV_BUILD_PYTHON "Build the emonav._core Python extension" ${_emonav_python_default})
option(EMONAV_BUILD_EXAMPLES "Build the C++ examples and benchmarks" ON)
include(CTest)  # defines BUILD_TESTING (ON unless told otherwise)

# ---- the library ---------------------------------------------------------------------------------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fcl 0.6 REQUIRED)  # Debian's libfcl-dev (0.7): the planner's obstacle distances
# Debian's libopencv-dev (4.6): perception (detection, video, tracking's homography).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio objdetect video calib3d dnn)

add_library(emonav STATIC
  cpp/src/assignment.cpp
  cpp/src/camera.cpp
  cpp/src/camera_io.cpp
  cpp/src/collision.cpp
  cpp/src/crowd.cpp
  cpp/src/detection.cpp
  cpp/src/detection_hog.cpp
  cpp/src/detection_mog2.cpp
  cpp/src/detection_onnx.cpp
  cpp/src/emotion.cpp
  cpp/src/enkf.cpp
  cpp/src/enkf_forecast.cpp
  cpp/src/enkf_update.cpp
  cpp/src/goal_router.cpp
  cpp/src/gvo.cpp
  cpp/src/gvo_stages.cpp
  cpp/src/kdtree.cpp
  cpp/src/look_ahead.cpp
  cpp/src/navgrid.cpp
  cpp/src/navigator.cpp
  cpp/src/negotiation.cpp
  cpp/src/obstacles.cpp
  cpp/src/orca.cpp
  cpp/src/orca_lp.cpp
  cpp/src/orca_obstacles.cpp
  cpp/src/param_tables.cpp
  cpp/src/perception.cpp
  cpp/src/perf_probes.cpp
  cpp/src/planner.cpp
  cpp/src/prediction.cpp
  cpp/src/prediction_rollout.cpp
  cpp/src/forecast_adapter.cpp
  cpp/src/proxemics.cpp
  cpp/src/replay.cpp
  cpp/src/replay_bound.cpp
  cpp/src/robot.cpp
  cpp/src/spacetime.cpp
  cpp/src/spacetime_field.cpp
  cpp/src/tracking.cpp
  cpp/src/tracking_filters.cpp
  cpp/src/video.cpp
)
add_library(emonav::emonav ALIAS emonav)
target_include_directories(emonav PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/cpp/include>
  $<INSTALL_INTERFACE:include>)
target_compile_features(emonav PUBLIC cxx_std_17)
target_link_libraries(emonav PRIVATE Eigen3::Eigen fcl)
# Public: detection.hpp and video.hpp take and give cv::Mat images.
target_link_libraries(emonav PUBLIC ${OpenCV_LIBS})

set(EMONAV_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(EMONAV_WERROR)
  list(APPEND EMONAV_WARNINGS -Werror)
endif()
target_compile_options(emonav PRIVATE ${EMONAV_WARNINGS})

# ---- Python extension ----------------------------------------------------------------------------
if(EMONAV_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_core
    bindings/module.cpp
    bindings/bind_bench.cpp
    bindings/bind_detection.cpp
    bindings/bind_emotion.cpp
    bindings/bind_enkf.cpp
    bindings/bind_navigation.cpp
    bindings/bind_obstacles.cpp
    bindings/bind_orca.cpp
    bindings/bind_perception.cpp
    bindings/bind_prediction.cpp
    bindings/bind_replay.cpp
    bindings/bind_results.cpp
    bindings/bind_tracking.cpp
  )
  target_link_libraries(_core PRIVATE emonav)
  target_compile_options(_core PRIVATE ${EMONAV_WARNINGS})
  install(TARGETS _core DESTINATION emonav)
endif()

# ---- C++ tests, examples, benchmarks -------------------------------------------------------------
if(EMONAV_BUILD_EXAMPLES)
  add_executable(crowd_example examples/crowd.cpp)
  target_link_libraries(crowd_example PRIVATE emonav)
  target_compile_options(crowd_example PRIVATE ${EMONAV_WARNINGS})
  add_executable(navigator_example examples/navigator.cpp)
  target_link_libraries(navigator_example PRIVATE emonav)
  target_compile_options(navigator_example PRIVATE ${EMONAV_WARNINGS})
  add_executable(track_example examples/track.cpp)
  target_link_libraries(track_example PRIVATE emonav)
  target_compile_options(track_example PRIVATE ${EMONAV_WARNINGS})
  add_executable(bench_orca benchmarks/bench_orca.cpp)
  target_link_libraries(bench_orca PRIVATE emonav)
  target_compile_options(bench_orca PRIVATE ${EMONAV_WARNINGS})
  # Differential dump of the planner's results (not a test: compare its output across a change).
  add_executable(gvo_dump tests/cpp/gvo_dump.cpp)
  target_link_libraries(gvo_dump PRIVATE emonav)
  target_compile_options(gvo_dump PRIVATE ${EMONAV_WARNINGS})
endif()

if(BUILD_TESTING AND NOT SKBUILD)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_executable(emonav_tests
    tests/cpp/test_assignment.cpp
    tests/cpp/test_camera.cpp
    tests/cpp/test_detection.cpp
    tests/cpp/test_enkf.cpp
    tests/cpp/test_forecast_adapter.cpp
    tests/cpp/test_gvo.cpp
    tests/cpp/test_gvo_feasibility.cpp
    tests/cpp/test_gvo_stages.cpp
    tests/cpp/test_kdtree.cpp
    tests/cpp/test_limits.cpp
    tests/cpp/test_look_ahead.cpp
    tests/cpp/test_navgrid.cpp
    tests/cpp/test_navigator.cpp
    tests/cpp/test_navigator_twin.cpp
    tests/cpp/test_negotiation.cpp
    tests/cpp/test_obstacles.cpp
    tests/cpp/test_orca.cpp
    tests/cpp/test_params.cpp
    tests/cpp/test_perf_probes.cpp
    tests/cpp/test_perception.cpp
    tests/cpp/test_prediction.cpp
    tests/cpp/test_replay.cpp
    tests/cpp/test_robot.cpp
    tests/cpp/test_robot_box.cpp
    tests/cpp/test_spacetime.cpp
    tests/cpp/test_stages.cpp
    tests/cpp/test_tracking.cpp
    tests/cpp/test_video.cpp
  )
  target_link_libraries(emonav_tests PRIVATE emonav GTest::gtest GTest::gtest_main)
  target_compile_options(emonav_tests PRIVATE ${EMONAV_WARNINGS})
  gtest_discover_tests(emonav_tests DISCOVERY_TIMEOUT 60)
  if(EMONAV_BUILD_EXAMPLES)
    add_test(NAME example_crowd COMMAND crowd_example)
    add_test(NAME example_navigator COMMAND navigator_example)
    add_test(NAME example_track COMMAND track_example --self-test)
    add_test(NAME benchmark_orca_smoke COMMAND bench_orca --agents 50 --steps 5)
  endif()
endif()

# ---- install for C++ users (an embedded control loop links emonav::emonav) --------------------
if(NOT SKBUILD)
  include(GNUInstallDirs)
  include(CMakePackageConfigHelpers)
  install(TARGETS emonav EXPORT emonavTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY cpp/include/emonav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT emonavTargets NAMESPACE emonav:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/emonav)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/emonavConfig.cmake
       "include(CMakeFindDependencyMacro)\nfind_dependency(Eigen3 3.3 NO_MODULE)\nfind_dependency(fcl 0.6)\n"
       "find_dependency(OpenCV 4)\n"
       "include(\${CMAKE_CURRENT_LIST_DIR}/emonavTargets.cmake)\n")
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/emonavConfigVersion.cmake
                                   COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/emonavConfig.cmake
                ${CMAKE_CURRENT_BINARY_DIR}/emonavConfigVersion.cmake
          DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/emonav)
endif()
