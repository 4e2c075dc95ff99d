cmake_minimum_required(VERSION 3.16)
project(vibrobed CXX)

# Release by default: the engine is the product, and Debug is 10x slower.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
option(VIBROBED_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VIBROBED_WITH_ROS "Build the ROS layer (node, bags, rostests)" ON)

set(VIBROBED_WARNINGS -Wall -Wextra -Wpedantic)
if(VIBROBED_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)

if(VIBROBED_WITH_ROS)
  find_package(catkin REQUIRED COMPONENTS
    roscpp rosbag std_msgs std_srvs geometry_msgs visualization_msgs rosgraph_msgs
    message_generation dynamic_reconfigure)

  add_message_files(DIRECTORY msg)
  add_service_files(DIRECTORY srv)
  generate_messages(DEPENDENCIES std_msgs geometry_msgs)
  generate_dynamic_reconfigure_options(cfg/Vibration.cfg)

  catkin_package(
    INCLUDE_DIRS include
    LIBRARIES vibrobed_core vibrobed_scene
    CATKIN_DEPENDS roscpp rosbag std_msgs std_srvs geometry_msgs visualization_msgs
                   rosgraph_msgs message_runtime dynamic_reconfigure)
endif()

# --- ROS-free core: the engine and the analysis math (Eigen + standard library only) ---
file(GLOB VIBROBED_CORE_SOURCES CONFIGURE_DEPENDS src/core/*.cpp src/analysis/*.cpp)
add_library(vibrobed_core ${VIBROBED_CORE_SOURCES})
target_include_directories(vibrobed_core PUBLIC include)
target_link_libraries(vibrobed_core PUBLIC Eigen3::Eigen)
target_compile_options(vibrobed_core PRIVATE ${VIBROBED_WARNINGS})

# --- Scene files: one YAML schema and validator, shared by the node and the command line ---
file(GLOB VIBROBED_SCENE_SOURCES CONFIGURE_DEPENDS src/io/*.cpp)
add_library(vibrobed_scene ${VIBROBED_SCENE_SOURCES})
target_include_directories(vibrobed_scene PUBLIC include)
target_link_libraries(vibrobed_scene PUBLIC vibrobed_core yaml-cpp fmt::fmt)
target_compile_options(vibrobed_scene PRIVATE ${VIBROBED_WARNINGS})

if(VIBROBED_WITH_ROS)
  include_directories(include ${catkin_INCLUDE_DIRS})
  # --- Thin ROS layer: node class, message converters, bag I/O ---
  file(GLOB VIBROBED_ROS_SOURCES CONFIGURE_DEPENDS src/ros/*.cpp)
  list(FILTER VIBROBED_ROS_SOURCES EXCLUDE REGEX ".*_main\\.cpp$")
  add_library(vibrobed_ros ${VIBROBED_ROS_SOURCES})
  target_link_libraries(vibrobed_ros PUBLIC vibrobed_scene vibrobed_core ${catkin_LIBRARIES} fmt::fmt)
  target_compile_options(vibrobed_ros PRIVATE ${VIBROBED_WARNINGS})
  target_compile_definitions(vibrobed_ros PRIVATE VIBROBED_VERSION="${vibrobed_VERSION}")
  add_dependencies(vibrobed_ros ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)

  add_executable(vibrobed_node src/ros/vibrobed_node_main.cpp)
  target_link_libraries(vibrobed_node vibrobed_ros)
  target_compile_options(vibrobed_node PRIVATE ${VIBROBED_WARNINGS})

  # --- Headless command line: runs scenes, the ensemble, wavelength tests, analysis ---
  file(GLOB VIBROBED_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
  add_executable(vibrobed ${VIBROBED_CLI_SOURCES})
  target_link_libraries(vibrobed vibrobed_ros vibrobed_scene vibrobed_core CLI11::CLI11 fmt::fmt TBB::tbb Threads::Threads)
  target_compile_options(vibrobed PRIVATE ${VIBROBED_WARNINGS})
  # `vibrobed` on the PATH after sourcing devel/setup.bash
  set_target_properties(vibrobed PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/bin)

  install(TARGETS vibrobed_core vibrobed_scene vibrobed_ros
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  install(TARGETS vibrobed_node vibrobed RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(DIRECTORY include/vibrobed/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
  install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
endif()

# --- Benchmarks (Google Benchmark): print figures, never part of the test suite ---
find_package(benchmark QUIET)
if(benchmark_FOUND)
  file(GLOB VIBROBED_BENCH_SOURCES CONFIGURE_DEPENDS bench/*.cpp)
  if(VIBROBED_BENCH_SOURCES)
    add_executable(vibrobed_bench ${VIBROBED_BENCH_SOURCES})
    target_link_libraries(vibrobed_bench vibrobed_scene vibrobed_core benchmark::benchmark)
  endif()
endif()

# --- Tests ---
# Each test/<module>/ directory of *_test.cpp files is one GoogleTest binary. With ROS they go
# through catkin (results in build/test_results); without ROS (-DVIBROBED_WITH_ROS=OFF) they
# are plain ctest tests, for quick work on the core.
set(VIBROBED_CORE_TESTS OFF)
if(VIBROBED_WITH_ROS AND CATKIN_ENABLE_TESTING)
  set(VIBROBED_CORE_TESTS ON)
elseif(NOT VIBROBED_WITH_ROS)
  enable_testing()
  set(VIBROBED_CORE_TESTS ON)
endif()
if(VIBROBED_CORE_TESTS)
  find_package(GTest REQUIRED)
  find_package(rapidcheck QUIET)
  foreach(module core analysis io)
    file(GLOB tests CONFIGURE_DEPENDS test/${module}/*_test.cpp)
    if(tests)
      if(VIBROBED_WITH_ROS)
        catkin_add_gtest(${module}_tests ${tests} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
      else()
        add_executable(${module}_tests ${tests})
        add_test(NAME ${module}_tests COMMAND ${module}_tests WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
      endif()
      target_link_libraries(${module}_tests vibrobed_scene vibrobed_core GTest::gtest_main)
      target_compile_definitions(${module}_tests PRIVATE VIBROBED_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
      if(rapidcheck_FOUND)
        target_link_libraries(${module}_tests rapidcheck)
        target_compile_definitions(${module}_tests PRIVATE VIBROBED_HAVE_RAPIDCHECK=1)
      endif()
    endif()
  endforeach()
endif()

if(VIBROBED_WITH_ROS AND CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # ROS-side gtests (bag I/O, converters) linking the ROS layer.
  file(GLOB ros_unit_tests CONFIGURE_DEPENDS test/ros/*_test.cpp)
  if(ros_unit_tests)
    catkin_add_gtest(ros_unit_tests ${ros_unit_tests})
    target_link_libraries(ros_unit_tests vibrobed_ros GTest::gtest_main)
  endif()

  # rostests: every test/ros/*.test file; helper test nodes in test/ros/nodes/*.cpp
  file(GLOB ros_test_nodes CONFIGURE_DEPENDS test/ros/nodes/*.cpp)
  foreach(src ${ros_test_nodes})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} EXCLUDE_FROM_ALL ${src})
    target_link_libraries(${name} vibrobed_ros ${catkin_LIBRARIES} ${GTEST_LIBRARIES} GTest::gtest Threads::Threads)
    add_dependencies(tests ${name})
  endforeach()
  # End-to-end command-line tests: each test/cli/*_test.sh gets the built `vibrobed` binary
  # as $1 and a scratch folder as $2; non-zero exit = failure.
  file(GLOB cli_tests CONFIGURE_DEPENDS test/cli/*_test.sh)
  foreach(t ${cli_tests})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME cli_${name} COMMAND bash ${t} $<TARGET_FILE:vibrobed> ${CMAKE_CURRENT_BINARY_DIR}/cli_test_${name}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  endforeach()

  # The node soak, 35 s (about 50 s wall in all; scripts/soak.sh, results in docs/ros.md).
  add_test(NAME ros_soak_35s COMMAND env VIBROBED_BUILD_DIR=${CMAKE_CURRENT_BINARY_DIR} SOAK_NO_BUILD=1
           bash scripts/soak.sh 35 ${CMAKE_CURRENT_BINARY_DIR}/soak_test WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(ros_soak_35s PROPERTIES TIMEOUT 120)

  file(GLOB ros_tests CONFIGURE_DEPENDS test/ros/*.test)
  foreach(t ${ros_tests})
    add_rostest(${t} DEPENDENCIES vibrobed_node vibrobed)
  endforeach()
endif()
