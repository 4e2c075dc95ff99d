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
# Debian's TBB ships its CMake config (TBB::tbb); cmake_modules' FindTBB is not wanted.
#catkin_lint: ignore_once missing_cmake_modules
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of trial files (libcrypto)
enable_language(C)  # FindHDF5 and FindMPI test-compile C
find_package(HDF5 REQUIRED COMPONENTS C)  # the H5MD trajectory backend (Debian's libhdf5)
# MPI (Debian's OpenMPI): `mpirun -np K vibrobed experiment` splits the trials over the ranks.
# Optional: without it (or with -DVIBROBED_WITH_MPI=OFF) a run is one process.
find_package(MPI COMPONENTS C QUIET)
option(VIBROBED_WITH_MPI "Distribute `vibrobed experiment` over MPI ranks" ${MPI_C_FOUND})
if(VIBROBED_WITH_MPI AND NOT MPI_C_FOUND)
  message(FATAL_ERROR "VIBROBED_WITH_MPI=ON but no MPI found (apt-get install libopenmpi-dev)")
endif()

if(VIBROBED_WITH_ROS)
  find_package(catkin REQUIRED COMPONENTS
    roscpp rosbag std_msgs std_srvs geometry_msgs visualization_msgs rosgraph_msgs
    message_generation dynamic_reconfigure actionlib actionlib_msgs tf2_ros topic_tools)

  add_message_files(DIRECTORY msg)
  add_service_files(DIRECTORY srv)
  add_action_files(DIRECTORY action)
  generate_messages(DEPENDENCIES std_msgs geometry_msgs actionlib_msgs)
  generate_dynamic_reconfigure_options(cfg/Vibration.cfg)

  catkin_package(
    INCLUDE_DIRS include
    LIBRARIES vibrobed_core vibrobed_scene vibrobed_experiment
    CATKIN_DEPENDS roscpp rosbag std_msgs std_srvs geometry_msgs visualization_msgs
                   rosgraph_msgs message_runtime dynamic_reconfigure actionlib actionlib_msgs
                   tf2_ros topic_tools)
endif()

# The package version, from package.xml (also without catkin).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/package.xml VIBROBED_PACKAGE_XML)
string(REGEX MATCH "<version>([^<]+)</version>" _ "${VIBROBED_PACKAGE_XML}")
set(VIBROBED_PACKAGE_VERSION "${CMAKE_MATCH_1}")

# Layering: every target names its own include directories (no directory-wide
# include_directories), so only the ROS targets see ROS's and the generated messages' paths.
# Debian installs ROS's headers into /usr/include, which every target sees; the layering test
# (scripts/check_layers.sh, ctest layering_check) therefore checks the compiled dependencies
# of core, analysis, io and experiment for ROS headers.
set(VIBROBED_INCLUDE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)

# --- ROS-free core: the engine and the analysis math (Eigen + standard library only) ---
file(GLOB VIBROBED_CORE_SOURCES CONFIGURE_DEPENDS src/core/*.cpp src/analysis/*.cpp)
add_library(vibrobed_core ${VIBROBED_CORE_SOURCES})
# The batched pair check vectorises only without errno and trap semantics (neither changes a
# value); no fused multiply-adds, so its bits are the one-pair check's (pair_batch.cpp).
set_source_files_properties(src/core/pair_batch.cpp PROPERTIES
  COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math;-ffp-contract=off")
target_include_directories(vibrobed_core PUBLIC ${VIBROBED_INCLUDE})
target_link_libraries(vibrobed_core PUBLIC Eigen3::Eigen)
target_compile_options(vibrobed_core PRIVATE ${VIBROBED_WARNINGS})
# As a shared library (catkin builds it so), the engine's calls to its own functions would go
# through the PLT and could not be inlined (ELF interposition). Nobody interposes them: bind
# them inside the library. Same bits; 2.3 % per event at N = 180 (docs/performance.md).
get_target_property(VIBROBED_CORE_TYPE vibrobed_core TYPE)
if(VIBROBED_CORE_TYPE STREQUAL "SHARED_LIBRARY" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(vibrobed_core PRIVATE -fno-semantic-interposition)
  target_link_options(vibrobed_core PRIVATE -Wl,-Bsymbolic-functions)
endif()

# --- Scene files: one YAML schema and validator, shared by the node and the command line ---
file(GLOB VIBROBED_SCENE_SOURCES CONFIGURE_DEPENDS src/io/*.cpp)
add_library(vibrobed_scene ${VIBROBED_SCENE_SOURCES})
target_include_directories(vibrobed_scene PUBLIC ${VIBROBED_INCLUDE})
target_link_libraries(vibrobed_scene PUBLIC vibrobed_core yaml-cpp fmt::fmt)
target_compile_options(vibrobed_scene PRIVATE ${VIBROBED_WARNINGS})

# --- Experiment layer (ROS-free, no CLI): ensemble runner, seeds, sampling, storage interface,
# the studies behind the subcommands ---
file(GLOB VIBROBED_EXPERIMENT_SOURCES CONFIGURE_DEPENDS src/experiment/*.cpp)
add_library(vibrobed_experiment ${VIBROBED_EXPERIMENT_SOURCES})
target_include_directories(vibrobed_experiment PUBLIC ${VIBROBED_INCLUDE})
target_link_libraries(vibrobed_experiment PUBLIC vibrobed_scene vibrobed_core fmt::fmt TBB::tbb Threads::Threads
                      PRIVATE OpenSSL::Crypto)
target_compile_options(vibrobed_experiment PRIVATE ${VIBROBED_WARNINGS})
target_compile_definitions(vibrobed_experiment PRIVATE VIBROBED_VERSION="${VIBROBED_PACKAGE_VERSION}")
target_link_libraries(vibrobed_experiment PRIVATE hdf5::hdf5)
if(VIBROBED_WITH_MPI)
  target_link_libraries(vibrobed_experiment PUBLIC MPI::MPI_C)
  target_compile_definitions(vibrobed_experiment PUBLIC VIBROBED_WITH_MPI=1)
endif()

if(VIBROBED_WITH_ROS)
  # generate_messages() adds the devel space's include folder (the generated messages)
  # directory-wide; ROS's own include paths are given to the ROS targets only.
  # --- Thin ROS layer: node class, message converters ---
  file(GLOB VIBROBED_ROS_SOURCES CONFIGURE_DEPENDS src/ros/*.cpp)
  list(FILTER VIBROBED_ROS_SOURCES EXCLUDE REGEX ".*_main\\.cpp$")
  # The manipulation controller is a client of the node only: not in vibrobed_ros (no engine).
  list(FILTER VIBROBED_ROS_SOURCES EXCLUDE REGEX ".*/manipulation_controller\\.cpp$")
  add_library(vibrobed_ros ${VIBROBED_ROS_SOURCES})
  target_include_directories(vibrobed_ros PUBLIC ${VIBROBED_INCLUDE} PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(vibrobed_ros PUBLIC vibrobed_scene vibrobed_core ${catkin_LIBRARIES} fmt::fmt)
  target_compile_options(vibrobed_ros PRIVATE ${VIBROBED_WARNINGS})
  target_compile_definitions(vibrobed_ros PRIVATE VIBROBED_VERSION="${VIBROBED_PACKAGE_VERSION}")
  add_dependencies(vibrobed_ros ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)

  # --- rosbag trajectory backend of the experiment layer ---
  add_library(vibrobed_bag src/bag/bag_trajectory.cpp)
  target_include_directories(vibrobed_bag PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(vibrobed_bag PUBLIC vibrobed_experiment vibrobed_ros)
  target_compile_options(vibrobed_bag PRIVATE ${VIBROBED_WARNINGS})

  add_executable(vibrobed_node src/ros/vibrobed_node_main.cpp)
  target_include_directories(vibrobed_node PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(vibrobed_node vibrobed_ros)
  target_compile_options(vibrobed_node PRIVATE ${VIBROBED_WARNINGS})

  # The soak's bag recorder (rosbag record without its fixed 100-message subscriber queue).
  add_executable(vibrobed_recorder src/ros/bag_recorder_main.cpp)
  target_include_directories(vibrobed_recorder PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(vibrobed_recorder vibrobed_ros)
  target_compile_options(vibrobed_recorder PRIVATE ${VIBROBED_WARNINGS})
  install(TARGETS vibrobed_recorder RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

  # The closed-loop manipulation demo's controller (docs/manipulation_controller.md): only the
  # node's topics, services and action; it links neither the engine nor vibrobed_ros.
  add_executable(vibrobed_manipulation_controller src/ros/manipulation_controller.cpp
                 src/ros/manipulation_controller_main.cpp)
  target_include_directories(vibrobed_manipulation_controller PRIVATE ${VIBROBED_INCLUDE}
                             ${catkin_INCLUDE_DIRS})
  target_link_libraries(vibrobed_manipulation_controller ${catkin_LIBRARIES} yaml-cpp fmt::fmt)
  target_compile_options(vibrobed_manipulation_controller PRIVATE ${VIBROBED_WARNINGS})
  add_dependencies(vibrobed_manipulation_controller ${PROJECT_NAME}_generate_messages_cpp)
  install(TARGETS vibrobed_manipulation_controller
          RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

# --- Headless command line: option parsing, one call into the experiment layer each ---
file(GLOB VIBROBED_CLI_SOURCES CONFIGURE_DEPENDS src/cli/*.cpp)
add_executable(vibrobed ${VIBROBED_CLI_SOURCES})
target_link_libraries(vibrobed vibrobed_experiment CLI11::CLI11 fmt::fmt)
target_compile_options(vibrobed PRIVATE ${VIBROBED_WARNINGS})
if(VIBROBED_WITH_ROS)
  target_link_libraries(vibrobed vibrobed_bag)
  target_compile_definitions(vibrobed PRIVATE VIBROBED_WITH_BAG=1)
  # `vibrobed` on the PATH after sourcing devel/setup.bash
  set_target_properties(vibrobed PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/bin)

  install(TARGETS vibrobed_core vibrobed_scene vibrobed_experiment vibrobed_ros vibrobed_bag
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  install(TARGETS vibrobed_node vibrobed RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(DIRECTORY include/vibrobed/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
  install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
  catkin_install_python(PROGRAMS scripts/figures.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
else()
  install(TARGETS vibrobed RUNTIME DESTINATION bin)
endif()

# --- Tests and benchmarks ---
# Each test/<module>/ directory of *_test.cpp files is one GoogleTest binary. With ROS they go
# through catkin (results in build/test_results, only with CATKIN_ENABLE_TESTING); without ROS
# (-DVIBROBED_WITH_ROS=OFF) they are plain ctest tests. `cmake --build B --target tests` builds
# them in both. Benchmarks (Google Benchmark) print figures and are never part of the suite.
set(VIBROBED_TEST_MODULES core analysis io experiment)

function(vibrobed_configure_unit_test target)
  target_link_libraries(${target} vibrobed_experiment vibrobed_scene vibrobed_core GTest::gtest_main)
  # the H5MD tests inspect the files' layout with HDF5 itself
  target_link_libraries(${target} hdf5::hdf5)
  target_compile_definitions(${target} PRIVATE VIBROBED_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  if(rapidcheck_FOUND)
    target_link_libraries(${target} rapidcheck)
    target_compile_definitions(${target} PRIVATE VIBROBED_HAVE_RAPIDCHECK=1)
  endif()
endfunction()

function(vibrobed_add_benchmarks)
  file(GLOB sources CONFIGURE_DEPENDS bench/*.cpp)
  if(benchmark_FOUND AND sources)
    add_executable(vibrobed_bench ${sources})
    target_link_libraries(vibrobed_bench vibrobed_scene vibrobed_core benchmark::benchmark)
  endif()
  # The engine alone, for callgrind, perf and alternating timings (docs/performance.md).
  add_executable(vibrobed_engine_speed bench/speed/engine_speed.cpp)
  target_link_libraries(vibrobed_engine_speed vibrobed_core CLI11::CLI11)
  target_compile_options(vibrobed_engine_speed PRIVATE ${VIBROBED_WARNINGS})
endfunction()

if(VIBROBED_WITH_ROS AND CATKIN_ENABLE_TESTING)
  find_package(GTest REQUIRED)
  find_package(rapidcheck QUIET)
  find_package(benchmark QUIET)
  find_package(rostest REQUIRED)
  vibrobed_add_benchmarks()
  foreach(module ${VIBROBED_TEST_MODULES})
    file(GLOB tests CONFIGURE_DEPENDS test/${module}/*_test.cpp)
    if(tests)
      catkin_add_gtest(${module}_tests ${tests} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
      vibrobed_configure_unit_test(${module}_tests)
    endif()
  endforeach()
  # The experiment tests also round-trip trial files through the bag backend (this build only).
  target_include_directories(experiment_tests PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(experiment_tests vibrobed_bag ${catkin_LIBRARIES})
  target_compile_definitions(experiment_tests PRIVATE VIBROBED_WITH_BAG=1)

  # ROS-side gtests (converters) linking the ROS layer.
  file(GLOB ros_unit_tests CONFIGURE_DEPENDS test/ros/*_test.cpp)
  if(ros_unit_tests)
    catkin_add_gtest(ros_unit_tests ${ros_unit_tests})
    target_include_directories(ros_unit_tests PRIVATE ${catkin_INCLUDE_DIRS})
    target_link_libraries(ros_unit_tests vibrobed_ros GTest::gtest_main)
  endif()
  # The manipulation controller's pure helpers, built from its own source (not vibrobed_ros:
  # the controller links no engine).
  catkin_add_gtest(manipulation_controller_tests test/ros/manipulation/manipulation_helpers_test.cpp
                   src/ros/manipulation_controller.cpp)
  target_include_directories(manipulation_controller_tests PRIVATE ${VIBROBED_INCLUDE}
                             ${catkin_INCLUDE_DIRS})
  target_link_libraries(manipulation_controller_tests ${catkin_LIBRARIES} yaml-cpp fmt::fmt
                        GTest::gtest_main)
  add_dependencies(manipulation_controller_tests ${PROJECT_NAME}_generate_messages_cpp)

  # rostests: every test/ros/*.test file; helper test nodes in test/ros/nodes/*.cpp
  file(GLOB ros_test_nodes CONFIGURE_DEPENDS test/ros/nodes/*.cpp)
  foreach(src ${ros_test_nodes})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} EXCLUDE_FROM_ALL ${src})
    target_include_directories(${name} PRIVATE ${catkin_INCLUDE_DIRS})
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
  add_test(NAME layering_check COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_layers.sh ${CMAKE_BINARY_DIR})

  # The node soak, 60 s at real_time_factor 0 (about 75 s wall in all; scripts/soak.sh, results
  # in docs/ros.md).
  add_test(NAME ros_soak_60s_rtf0 COMMAND env VIBROBED_BUILD_DIR=${CMAKE_CURRENT_BINARY_DIR} SOAK_NO_BUILD=1 SOAK_RTF=0
           bash scripts/soak.sh 60 ${CMAKE_CURRENT_BINARY_DIR}/soak_test WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  # Alone: beside other tests on 2 cores its subscriber falls behind and drops samples.
  set_tests_properties(ros_soak_60s_rtf0 PROPERTIES TIMEOUT 180 RUN_SERIAL TRUE)

  # test/ros/recorder.test (rostest vibrobed_recorder, registered by the glob below) starts the
  # recorder itself: `make tests` builds it too.
  add_dependencies(tests vibrobed_recorder)
  file(GLOB ros_tests CONFIGURE_DEPENDS test/ros/*.test)
  # test/ros/manipulation_demo.test (test-name vibrobed_manipulation_demo) also needs the
  # manipulation controller.
  list(FILTER ros_tests EXCLUDE REGEX ".*/manipulation_demo\\.test$")
  foreach(t ${ros_tests})
    add_rostest(${t} DEPENDENCIES vibrobed_node vibrobed)
  endforeach()
  add_rostest(test/ros/manipulation_demo.test
              DEPENDENCIES vibrobed_node vibrobed_manipulation_controller manipulation_demo_test_node)
elseif(NOT VIBROBED_WITH_ROS)
  #catkin_lint: skip
  enable_testing()
  find_package(GTest REQUIRED)
  find_package(rapidcheck QUIET)
  find_package(benchmark QUIET)
  vibrobed_add_benchmarks()
  add_custom_target(tests)
  foreach(module ${VIBROBED_TEST_MODULES})
    file(GLOB tests CONFIGURE_DEPENDS test/${module}/*_test.cpp)
    if(tests)
      add_executable(${module}_tests EXCLUDE_FROM_ALL ${tests})
      vibrobed_configure_unit_test(${module}_tests)
      add_dependencies(tests ${module}_tests)
      add_test(NAME ${module}_tests COMMAND ${module}_tests WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
    endif()
  endforeach()
  add_test(NAME layering_check COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts/check_layers.sh ${CMAKE_BINARY_DIR})
endif()
