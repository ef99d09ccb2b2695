# The fuzz test of the input parser: one CTest that builds fuzz/target with
# clang++ (libFuzzer + address + undefined sanitizers) and runs it on fuzz/corpus for a bounded
# number of inputs. See run_fuzz.cmake.
find_program(FIBERSHEAR_FUZZ_CXX NAMES clang++ clang++-14 clang++-15 clang++-16
             DOC "clang++ with libFuzzer, for the fuzz test")
if(NOT FIBERSHEAR_FUZZ_CXX)
  # The test still exists and fails with the explanation: a suite that silently skips its fuzz
  # test would look clean.
  set(FIBERSHEAR_FUZZ_CXX "")
endif()
add_test(NAME fuzz.config_parser
         COMMAND ${CMAKE_COMMAND} "-DCLANGXX=${FIBERSHEAR_FUZZ_CXX}"
                 "-DSOURCE_DIR=${PROJECT_SOURCE_DIR}" "-DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/work"
                 "-DGENERATOR=${CMAKE_GENERATOR}" "-DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}"
                 -DRUNS=20000 -DMAX_TIME=60 -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.cmake)
set_tests_properties(fuzz.config_parser PROPERTIES LABELS unit TIMEOUT 600)
