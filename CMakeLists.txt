cmake_minimum_required(VERSION 3.25)
project(tmls VERSION 0.1.0 LANGUAGES CXX)

# Release by default: surveyors run this on long surveys.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(TMLS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TMLS_BUILD_BENCH "Build the benchmarks under bench/" ON)
option(TMLS_WERROR "Treat warnings as errors" OFF)
option(TMLS_FUZZ "Build the libFuzzer harnesses under fuzz/ (clang; ASan + UBSan)" OFF)

# Unity builds: each library and each test executable is compiled as one unit, so
# Eigen, fmt, GoogleTest and the project's own headers are parsed once per library
# instead of once per file: a fresh build of the tests takes about half the time.
# The names in a file's anonymous namespace must therefore be unique in its library.
# -DCMAKE_UNITY_BUILD=OFF builds file by file (quicker after a one-file edit).
if(NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
endif()
if(NOT DEFINED CMAKE_UNITY_BUILD_BATCH_SIZE)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 0)
endif()
if(CMAKE_UNITY_BUILD AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # Inside a unity unit a .cpp file is an included file, so GCC takes the types of its
  # anonymous namespace for a header's and warns when a class of the file uses them.
  add_compile_options(-Wno-subobject-linkage)
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
# Most test executables' own sources (tests/*/) are compiled without optimisation:
# they hold GoogleTest's macros and the checks, while the code under test is in the
# libraries, compiled with the build type's flags (-O3 in Release, -O1 in the sanitizer
# tree). Optimising them took about a third of their compile time. A module whose
# tests simulate surveys or run them through the solver keeps the build's flags
# (tmls_add_module OPTIMISED_TESTS: sim, nav, scan): the library's inline code its tests
# instantiate would otherwise run unoptimised too (the linker keeps one copy of it),
# and under the sanitizers those tests took two to twelve times as long.
# -DTMLS_TEST_COMPILE_OPTIONS= builds every test with the build type's flags.
set(TMLS_TEST_COMPILE_OPTIONS "-O0" CACHE STRING "Compile options added to the sources of the test executables without OPTIMISED_TESTS")
if(TMLS_WERROR)
  add_compile_options(-Werror)
endif()
# The sanitizer tree: AddressSanitizer and UndefinedBehaviorSanitizer. With TMLS_FUZZ
# (clang) the same tree also builds the libFuzzer harnesses under fuzz/ (which add
# libFuzzer's coverage instrumentation to the libraries they fuzz), so one build
# serves the sanitized tests and the fuzzers.
if(TMLS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TMLS_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(TMLS_SANITIZE ON)
endif()
if(TMLS_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
pkg_check_modules(PROJ REQUIRED IMPORTED_TARGET proj>=9)
find_package(nlohmann_json 3 REQUIRED)
find_package(TBB REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(pugixml REQUIRED)
find_package(ZLIB REQUIRED)
pkg_check_modules(DXFLIB REQUIRED IMPORTED_TARGET dxflib)

include(cmake/TmlsPch.cmake)
include(cmake/TmlsModule.cmake)
enable_testing()

# What `make test` builds: every test executable (added by tmls_add_module) and the
# tmls executable the command-line tests run; no benchmark.
add_custom_target(tmls_tests)

# The tmls executable (apps/tmls) is defined before the libraries it links: Ninja
# starts the compilations that are ready in the order the targets are defined, so its
# unit (one of the largest) is compiled beside the libraries' rather than alone at the
# end of a fresh build.
file(GLOB TMLS_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/tmls/*.cpp)
add_executable(tmls ${TMLS_APP_SOURCES})
target_link_libraries(tmls PRIVATE tmls_pipeline tmls_analysis tmls_sim tmls_calib CLI11::CLI11)
tmls_use_pch(tmls)
add_dependencies(tmls_tests tmls)

# Layers, each depending only on those below it (docs/architecture.md).
tmls_add_module(core     DEPS Eigen3::Eigen fmt::fmt)
tmls_add_module(io       DEPS tmls_core PkgConfig::TOMLPP PkgConfig::PROJ TBB::tbb)
# The LAZ codec lives in its own folder of the io layer (src/tmls/io/laz).
file(GLOB TMLS_LAZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/tmls/io/laz/*.cpp)
target_sources(tmls_io PRIVATE ${TMLS_LAZ_SOURCES})
# In a unity build the codec's files are still compiled one by one (not in the
# sanitizer tree, whose speed does not matter): inside the io layer's single unit GCC
# inlines less into the coder's per-point passes, and LAZ writing was 10 to 13 %
# slower (laz_bench BM_Write).
if(NOT TMLS_SANITIZE)
  set_source_files_properties(${TMLS_LAZ_SOURCES} PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
endif()
# The COPC writer too (src/tmls/io/copc): the octree, its records and its scratch file.
file(GLOB TMLS_COPC_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/tmls/io/copc/*.cpp)
target_sources(tmls_io PRIVATE ${TMLS_COPC_SOURCES})
tmls_add_module(sim      DEPS tmls_io TBB::tbb Threads::Threads OPTIMISED_TESTS)
tmls_add_module(nav      DEPS tmls_io TEST_DEPS tmls_sim OPTIMISED_TESTS)
tmls_add_module(scan     DEPS tmls_nav TBB::tbb Threads::Threads TEST_DEPS tmls_sim OPTIMISED_TESTS)
tmls_add_module(calib    DEPS tmls_io TEST_DEPS tmls_sim)
tmls_add_module(report   DEPS tmls_io nlohmann_json::nlohmann_json ZLIB::ZLIB)
tmls_add_module(analysis DEPS tmls_io TBB::tbb pugixml::pugixml PkgConfig::DXFLIB nlohmann_json::nlohmann_json TEST_DEPS tmls_pipeline tmls_sim)
tmls_add_module(pipeline DEPS tmls_report tmls_scan tmls_nav nlohmann_json::nlohmann_json TEST_DEPS tmls_sim)

# Tests read their data from tests/data/ only. The project's shared data folder, when
# it sits beside the checkout, is read by one test: the copies must not drift from it.
target_compile_definitions(tmls_io_tests PRIVATE TMLS_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared")


# Command-line tests: shell scripts under tests/cli run against build/bin/tmls.
file(GLOB TMLS_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/cli/*.sh)
foreach(script ${TMLS_CLI_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli.${name} COMMAND bash ${script} $<TARGET_FILE:tmls> ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  # COST: ctest -j starts these long scripts first, so that none of them is left
  # running alone at the end of the suite.
  set_tests_properties(cli.${name} PROPERTIES LABELS "cli" TIMEOUT 900 COST 60)
endforeach()

if(TMLS_FUZZ)
  add_subdirectory(fuzz)
endif()

if(TMLS_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB TMLS_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*_bench.cpp)
  # What `make bench` builds: every benchmark and the tmls executable.
  add_custom_target(tmls_benches)
  add_dependencies(tmls_benches tmls)
  foreach(src ${TMLS_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE tmls_pipeline tmls_analysis tmls_sim tmls_calib benchmark::benchmark)
    tmls_use_pch(${name})
    add_dependencies(tmls_benches ${name})
  endforeach()
endif()
