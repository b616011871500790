# Precompiled headers: the third-party and standard headers nearly every translation
# unit includes are parsed once per build tree instead of once per .cpp file.
#
# Three hosts are compiled, and every other target reuses one of them
# (target_precompile_headers REUSE_FROM), so each build tree compiles three headers only:
#   tmls_pch                   the standard library, Eigen, fmt      libraries, tmls, benches
#   tmls_test_pch              the same plus GoogleTest, GoogleMock  tests with the build's flags
#   tmls_test_unoptimised_pch  the same, TMLS_TEST_COMPILE_OPTIONS   the other tests
#
# Sources never rely on this: every file still includes what it uses, and
# -DTMLS_PCH=OFF builds without it (do that once before landing a file with a new
# include, to be sure it includes what it needs).
#
# Adding a header here pays only when many translation units include it: compiling
# the host costs a few seconds, and a larger header costs every unit that does not
# need it a little load time. toml++ (two units), nlohmann/json (a handful of units in
# report and pipeline) and CLI11 (the app's main) are therefore left out: measured on
# this project, they cost the units that do not use them more than they save.

option(TMLS_PCH "Precompile the common third-party and standard headers" ON)

set(TMLS_PCH_HEADERS
  <algorithm> <array> <chrono> <cmath> <cstddef> <cstdint> <cstdio> <filesystem>
  <fstream> <limits> <map> <memory> <optional> <random> <set> <span> <sstream>
  <stdexcept> <string> <string_view> <utility> <vector>
  <Eigen/Dense>
  <fmt/format.h>)
set(TMLS_TEST_PCH_HEADERS ${TMLS_PCH_HEADERS} <gtest/gtest.h> <gmock/gmock.h>)

if(TMLS_PCH)
  # ccache caches precompiled-header builds only with this sloppiness.
  if(CMAKE_CXX_COMPILER_LAUNCHER MATCHES "ccache" AND NOT CMAKE_CXX_COMPILER_LAUNCHER MATCHES "CCACHE_SLOPPINESS")
    set(CMAKE_CXX_COMPILER_LAUNCHER
      ${CMAKE_COMMAND} -E env "CCACHE_SLOPPINESS=pch_defines,time_macros,include_file_mtime,include_file_ctime"
      ${CMAKE_CXX_COMPILER_LAUNCHER})
  endif()

  set(stub ${CMAKE_BINARY_DIR}/generated/pch_host.cpp)
  file(WRITE ${stub} "// compiled only to host the precompiled header\n")

  add_library(tmls_pch OBJECT ${stub})
  target_link_libraries(tmls_pch PRIVATE Eigen3::Eigen fmt::fmt)
  target_precompile_headers(tmls_pch PRIVATE ${TMLS_PCH_HEADERS})

  add_library(tmls_test_pch OBJECT ${stub})
  target_link_libraries(tmls_test_pch PRIVATE Eigen3::Eigen fmt::fmt GTest::gtest GTest::gmock)
  target_precompile_headers(tmls_test_pch PRIVATE ${TMLS_TEST_PCH_HEADERS})

  # A precompiled header serves only units compiled with its own optimisation: the
  # tests built with TMLS_TEST_COMPILE_OPTIONS have their own.
  if(TMLS_TEST_COMPILE_OPTIONS)
    add_library(tmls_test_unoptimised_pch OBJECT ${stub})
    target_link_libraries(tmls_test_unoptimised_pch PRIVATE Eigen3::Eigen fmt::fmt GTest::gtest GTest::gmock)
    target_precompile_headers(tmls_test_unoptimised_pch PRIVATE ${TMLS_TEST_PCH_HEADERS})
    target_compile_options(tmls_test_unoptimised_pch PRIVATE ${TMLS_TEST_COMPILE_OPTIONS})
  endif()
endif()

# tmls_use_pch(TARGET [TEST | TEST_UNOPTIMISED]): TARGET reuses the common precompiled
# header (a test one with TEST, or TEST_UNOPTIMISED for TMLS_TEST_COMPILE_OPTIONS).
function(tmls_use_pch target)
  if(NOT TMLS_PCH)
    return()
  endif()
  cmake_parse_arguments(ARG "TEST;TEST_UNOPTIMISED" "" "" ${ARGN})
  if(ARG_TEST_UNOPTIMISED)
    target_precompile_headers(${target} REUSE_FROM tmls_test_unoptimised_pch)
  elseif(ARG_TEST)
    target_precompile_headers(${target} REUSE_FROM tmls_test_pch)
  else()
    target_precompile_headers(${target} REUSE_FROM tmls_pch)
  endif()
endfunction()
