# libFuzzer harnesses, built when TMLS_FUZZ=ON with clang, in the sanitizer tree (every
# library there is compiled with -fsanitize=address,undefined: top CMakeLists.txt).
# The libraries the harnesses fuzz also get libFuzzer's coverage instrumentation
# (-fsanitize=fuzzer-no-link): the fuzzer needs it to find new paths, and the other
# libraries' tests run faster without it. Each harness links -fsanitize=fuzzer.
#
# One harness = one NAME_fuzz.cpp here, one seed folder corpus/NAME/ and one line:
#   tmls_add_fuzzer(NAME DEPS tmls_<module> ...)
# It builds fuzz_NAME and registers the ctest `fuzz.NAME` (label "fuzz"), which runs it
# for TMLS_FUZZ_SECONDS on a copy of its seeds (fuzz/run.sh).
set(TMLS_FUZZ_SECONDS 10 CACHE STRING "Seconds each harness runs under ctest")
add_custom_target(tmls_fuzzers)

set(TMLS_FUZZED_LIBRARIES tmls_core tmls_io tmls_calib)
# A precompiled header must be built with the same instrumentation as its users, so
# these libraries parse their headers themselves (they are unity-built: a few times).
foreach(lib ${TMLS_FUZZED_LIBRARIES})
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
  set_target_properties(${lib} PROPERTIES DISABLE_PRECOMPILE_HEADERS ON)
endforeach()

function(tmls_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}_fuzz.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARG_DEPS})
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer-no-link)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(tmls_fuzzers fuzz_${name})
  add_test(NAME fuzz.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh $<TARGET_FILE_DIR:fuzz_${name}> ${TMLS_FUZZ_SECONDS} ${name})
  set_tests_properties(fuzz.${name} PROPERTIES LABELS "fuzz" TIMEOUT 3600 COST 30)
endfunction()

tmls_add_fuzzer(csv DEPS tmls_io)
tmls_add_fuzzer(survey_toml DEPS tmls_io)
tmls_add_fuzzer(las DEPS tmls_io)
tmls_add_fuzzer(laz DEPS tmls_io)
tmls_add_fuzzer(calibration DEPS tmls_calib)
