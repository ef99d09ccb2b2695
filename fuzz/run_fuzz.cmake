# Builds the libFuzzer target of the input parser with clang++ and runs it for a bounded
# number of inputs on the seed corpus (CTest `fuzz.config_parser`, label unit). Fails with a
# clear message when clang++ or libFuzzer is missing (the Makefile's `deps` installs clang-14
# and libclang-rt-14-dev; configure with -DFIBERSHEAR_FUZZ=OFF to leave the test out).
#   cmake -DCLANGXX=... -DSOURCE_DIR=... -DWORK_DIR=... [-DRUNS=20000] [-DMAX_TIME=60]
#         [-DGENERATOR=Ninja] [-DMAKE_PROGRAM=...] -P run_fuzz.cmake
cmake_minimum_required(VERSION 3.25)
if(NOT DEFINED RUNS)
  set(RUNS 20000)
endif()
if(NOT DEFINED MAX_TIME)
  set(MAX_TIME 60)
endif()
string(CONCAT missing_hint
       "the fuzz test needs clang++ with libFuzzer (Debian 12: packages clang-14 and "
       "libclang-rt-14-dev, which `make deps` installs), or configure with "
       "-DFIBERSHEAR_FUZZ=OFF")
if(NOT CLANGXX OR NOT EXISTS "${CLANGXX}")
  message(FATAL_ERROR "clang++ not found: ${missing_hint}")
endif()

# libFuzzer present? A three-line target tells more reliably than looking for the runtime file,
# whose name and directory differ between clang versions.
file(MAKE_DIRECTORY "${WORK_DIR}/probe")
file(WRITE "${WORK_DIR}/probe/probe.cpp"
     "#include <cstddef>\n#include <cstdint>\n"
     "extern \"C\" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n")
execute_process(COMMAND "${CLANGXX}" -fsanitize=fuzzer,address,undefined
                        "${WORK_DIR}/probe/probe.cpp" -o "${WORK_DIR}/probe/probe"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${CLANGXX} cannot link -fsanitize=fuzzer,address,undefined "
                      "(libFuzzer missing?): ${missing_hint}\n${out}")
endif()

set(generator_args "")
if(GENERATOR)
  list(APPEND generator_args -G "${GENERATOR}")
endif()
if(MAKE_PROGRAM)
  list(APPEND generator_args "-DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM}")
endif()
if(NOT EXISTS "${WORK_DIR}/build/CMakeCache.txt")
  execute_process(COMMAND "${CMAKE_COMMAND}" -S "${SOURCE_DIR}/fuzz/target"
                          -B "${WORK_DIR}/build" ${generator_args}
                          "-DCMAKE_CXX_COMPILER=${CLANGXX}" "-DFIBERSHEAR_SOURCE_DIR=${SOURCE_DIR}"
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    file(REMOVE_RECURSE "${WORK_DIR}/build")
    message(FATAL_ERROR "configuring the fuzz target failed")
  endif()
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${WORK_DIR}/build" -j 2 RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the fuzz target failed")
endif()

# A fresh working corpus each time (libFuzzer adds its new inputs to the first directory) and a
# fixed seed: the run is reproducible. Findings are written to WORK_DIR/crash-* etc.
file(REMOVE_RECURSE "${WORK_DIR}/corpus")
file(MAKE_DIRECTORY "${WORK_DIR}/corpus")
file(GLOB old_artifacts "${WORK_DIR}/crash-*" "${WORK_DIR}/timeout-*" "${WORK_DIR}/oom-*"
     "${WORK_DIR}/leak-*")
if(old_artifacts)
  file(REMOVE ${old_artifacts})
endif()
# Seeds: fuzz/corpus (valid cases, overrides, typical mistakes) and the example cases.
set(seed_dirs "${SOURCE_DIR}/fuzz/corpus")
if(IS_DIRECTORY "${SOURCE_DIR}/examples")
  list(APPEND seed_dirs "${SOURCE_DIR}/examples")
endif()
execute_process(COMMAND "${WORK_DIR}/build/fuzz_config" -seed=1 -runs=${RUNS}
                        -max_total_time=${MAX_TIME} -timeout=10 -rss_limit_mb=2048
                        -max_len=4096 -print_final_stats=1
                        "-dict=${SOURCE_DIR}/fuzz/config.dict"
                        "-artifact_prefix=${WORK_DIR}/"
                        "${WORK_DIR}/corpus" ${seed_dirs}
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  file(GLOB artifacts "${WORK_DIR}/crash-*" "${WORK_DIR}/timeout-*" "${WORK_DIR}/oom-*"
       "${WORK_DIR}/leak-*")
  message(FATAL_ERROR "the fuzz target found a problem (status ${rc}); the input is in: "
                      "${artifacts}\nreplay it with: ${WORK_DIR}/build/fuzz_config <file>")
endif()
message(STATUS "fuzz target ran ${RUNS} inputs (or ${MAX_TIME} s) clean")
