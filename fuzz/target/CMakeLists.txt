# The libFuzzer build of the input parser: a separate project, configured with clang++ by
# fuzz/run_fuzz.cmake (the main build may use g++, which has no libFuzzer). toml++ is used
# header-only here so that the TOML parser itself is instrumented for coverage and sanitizers.
cmake_minimum_required(VERSION 3.25)
project(fibershear_fuzz LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

set(FIBERSHEAR_SOURCE_DIR "" CACHE PATH "the fibershear source tree")
find_package(nlohmann_json REQUIRED)
find_path(TOMLPP_INCLUDE_DIR toml++/toml.h REQUIRED)

add_executable(fuzz_config ${FIBERSHEAR_SOURCE_DIR}/fuzz/fuzz_config.cpp
               ${FIBERSHEAR_SOURCE_DIR}/src/io/Config.cpp
               ${FIBERSHEAR_SOURCE_DIR}/src/io/Output.cpp
               ${FIBERSHEAR_SOURCE_DIR}/src/simulation/DerivedQuantities.cpp
               ${FIBERSHEAR_SOURCE_DIR}/src/simulation/CostModel.cpp)
target_include_directories(fuzz_config PRIVATE ${FIBERSHEAR_SOURCE_DIR}/src ${TOMLPP_INCLUDE_DIR})
# toml++'s internal assertions are off, as in the Release build the program links (Debian's
# libtomlplusplus, g++, NDEBUG): toml++ 3.3 asserts a precondition in parse_key() that
# malformed table headers ("[[[1]]]", "[\x1c") violate (marzer/tomlplusplus PR #301), and
# then reports an ordinary parse_error. With the assertion on, every run stops at that known
# library bug. Defining TOML_ASSERT ourselves (rather than NDEBUG) also keeps clang from turning
# the precondition into __builtin_assume, i.e. undefined behaviour; the sanitizers still see
# whatever the parser does next. -DFUZZ_TOML_ASSERTS=ON puts the assertions back.
option(FUZZ_TOML_ASSERTS "Keep toml++'s internal assertions in the fuzz build" OFF)
target_compile_definitions(fuzz_config PRIVATE TOML_HEADER_ONLY=1)
if(NOT FUZZ_TOML_ASSERTS)
  target_compile_options(fuzz_config PRIVATE -include
                         ${CMAKE_CURRENT_SOURCE_DIR}/toml_release_asserts.hpp)
endif()
target_link_libraries(fuzz_config PRIVATE nlohmann_json::nlohmann_json)
set(sanitizers -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
target_compile_options(fuzz_config PRIVATE ${sanitizers} -O1 -g -fno-omit-frame-pointer)
target_link_options(fuzz_config PRIVATE ${sanitizers})
