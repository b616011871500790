# tmls_add_module(NAME DEPS ... [TEST_DEPS ...] [OPTIMISED_TESTS])
#
# One library per layer: every src/tmls/NAME/*.cpp becomes tmls_NAME; every
# tests/NAME/*_test.cpp is compiled into tmls_NAME_tests and registered with ctest
# (one ctest entry per GoogleTest case) and added to the tmls_tests target (what
# `make test` builds). New files need no CMake edit.
#
# The test sources are compiled with TMLS_TEST_COMPILE_OPTIONS (CMakeLists.txt), or,
# with OPTIMISED_TESTS, with the build type's flags like the libraries.
function(tmls_add_module name)
  cmake_parse_arguments(ARG "OPTIMISED_TESTS" "" "DEPS;TEST_DEPS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/tmls/${name}/*.cpp)
  if(NOT sources)
    set(stub ${CMAKE_BINARY_DIR}/generated/${name}_empty.cpp)
    file(WRITE ${stub} "// module ${name} has no sources yet\n")
    set(sources ${stub})
  endif()
  add_library(tmls_${name} STATIC ${sources})
  target_include_directories(tmls_${name} PUBLIC ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(tmls_${name} PUBLIC ${ARG_DEPS})
  target_compile_definitions(tmls_${name} PUBLIC TMLS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  tmls_use_pch(tmls_${name})

  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${name}/*_test.cpp)
  if(tests)
    add_executable(tmls_${name}_tests ${tests})
    target_link_libraries(tmls_${name}_tests PRIVATE tmls_${name} ${ARG_TEST_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
    target_compile_definitions(tmls_${name}_tests PRIVATE
      TMLS_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data"
      TMLS_BINARY_DIR="${CMAKE_BINARY_DIR}")
    if(ARG_OPTIMISED_TESTS OR NOT TMLS_TEST_COMPILE_OPTIONS)
      tmls_use_pch(tmls_${name}_tests TEST)
    else()
      target_compile_options(tmls_${name}_tests PRIVATE ${TMLS_TEST_COMPILE_OPTIONS})
      tmls_use_pch(tmls_${name}_tests TEST_UNOPTIMISED)
    endif()
    add_dependencies(tmls_tests tmls_${name}_tests)
    include(GoogleTest)
    gtest_discover_tests(tmls_${name}_tests PROPERTIES LABELS ${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()
