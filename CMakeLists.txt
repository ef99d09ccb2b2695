cmake_minimum_required(VERSION 3.25)
project(fibershear VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FIBERSHEAR_TESTS "Build the test suite" ON)
option(FIBERSHEAR_BENCH "Build the benchmarks" ON)
option(FIBERSHEAR_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(FIBERSHEAR_NATIVE "Optimise for the build machine (-march=native, no FP contraction)" OFF)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_library(FFTW3_OMP_LIB fftw3_omp REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json REQUIRED)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)

add_library(fibershear_warnings INTERFACE)
target_compile_options(fibershear_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wconversion
                       -Wno-sign-conversion -Wnull-dereference -Wdouble-promotion
                       -Wformat=2 -Wimplicit-fallthrough)
if(FIBERSHEAR_SANITIZE)
  target_compile_options(fibershear_warnings INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer)
  target_link_options(fibershear_warnings INTERFACE -fsanitize=address,undefined)
endif()
if(FIBERSHEAR_NATIVE)
  # The build machine's vector instructions, without contracting a * b + c into fused
  # multiply-adds: contraction rounds differently wherever the compiler applies it, so the
  # serial and the MPI slab code paths, and a build with and without this option, would no
  # longer agree bit for bit (docs/performance.md, "The build").
  target_compile_options(fibershear_warnings INTERFACE -march=native -ffp-contract=off)
endif()

# One static library per module (docs/design.md section 5); a module links only the modules
# it includes, each listed before it. `core` is headers only.
function(fibershear_module name)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  add_library(fibershear_${name} STATIC ${sources})
  target_link_libraries(fibershear_${name} PUBLIC ${ARGN} OpenMP::OpenMP_CXX
                        PRIVATE fibershear_warnings)
endfunction()

add_library(fibershear_core INTERFACE)
target_include_directories(fibershear_core INTERFACE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(fibershear_core INTERFACE FIBERSHEAR_VERSION="${PROJECT_VERSION}")
fibershear_module(grid fibershear_core)
fibershear_module(fluid fibershear_grid PkgConfig::FFTW3 ${FFTW3_OMP_LIB})
fibershear_module(fibers fibershear_core)
fibershear_module(coupling fibershear_grid fibershear_fibers)
fibershear_module(interactions fibershear_fibers)
fibershear_module(rheology fibershear_fibers PkgConfig::GSL)
fibershear_module(io fibershear_core fibershear_grid fibershear_fibers tomlplusplus::tomlplusplus
                  nlohmann_json::nlohmann_json HDF5::HDF5)
fibershear_module(analysis fibershear_io)
fibershear_module(simulation fibershear_fluid fibershear_coupling fibershear_interactions
                  fibershear_rheology fibershear_io)

# The MPI parts (src/parallel, docs/scaling.md): AUTO builds them when MPI is found, ON
# requires MPI, OFF leaves them out. Only this module includes mpi.h; fibershear_lib does not
# link it, the command does (below).
set(FIBERSHEAR_MPI AUTO CACHE STRING "Build the MPI parts (src/parallel): AUTO, ON or OFF")
set_property(CACHE FIBERSHEAR_MPI PROPERTY STRINGS AUTO ON OFF)
string(TOUPPER "${FIBERSHEAR_MPI}" fibershear_mpi_mode)
if(fibershear_mpi_mode STREQUAL "AUTO")
  find_package(MPI COMPONENTS CXX)
elseif(FIBERSHEAR_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()
if(MPI_CXX_FOUND AND (fibershear_mpi_mode STREQUAL "AUTO" OR FIBERSHEAR_MPI))
  fibershear_module(parallel fibershear_fluid MPI::MPI_CXX)
  # The C API only: leave out the deprecated C++ bindings' headers.
  target_compile_definitions(fibershear_parallel PUBLIC OMPI_SKIP_MPICXX MPICH_SKIP_MPICXX)
  message(STATUS "fibershear: building the MPI parts (src/parallel)")
else()
  message(STATUS "fibershear: not building the MPI parts (FIBERSHEAR_MPI=${FIBERSHEAR_MPI})")
endif()

# libfibershear: the whole library.
add_library(fibershear_lib INTERFACE)
target_link_libraries(fibershear_lib INTERFACE fibershear_simulation fibershear_analysis)
add_library(fibershear::lib ALIAS fibershear_lib)

file(GLOB_RECURSE app_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/app/*.cpp)
add_executable(fibershear ${app_sources})
target_link_libraries(fibershear PRIVATE fibershear_lib CLI11::CLI11 fibershear_warnings)
if(TARGET fibershear_parallel)
  # Under mpirun the command runs one case on all ranks (docs/scaling.md); it reaches MPI only
  # through parallel/MpiRun.hpp, which does not include mpi.h.
  target_link_libraries(fibershear PRIVATE fibershear_parallel)
  target_compile_definitions(fibershear PRIVATE FIBERSHEAR_HAVE_MPI)
endif()

# `cmake --install BUILD --prefix PREFIX`: the command under PREFIX/bin, the documentation and
# the example cases under PREFIX/share/doc/fibershear (docs/scaling.md, "Building on a cluster").
include(GNUInstallDirs)
install(TARGETS fibershear RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs examples DESTINATION ${CMAKE_INSTALL_DOCDIR})

if(FIBERSHEAR_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(FIBERSHEAR_BENCH)
  add_subdirectory(bench)
endif()

# The libFuzzer test of the input parser (fuzz/): built with clang++ in its own
# sub-build when the test runs.
option(FIBERSHEAR_FUZZ "Add the fuzz test of the input parser (needs clang++ and libFuzzer)"
       ${FIBERSHEAR_TESTS})
if(FIBERSHEAR_TESTS AND FIBERSHEAR_FUZZ)
  add_subdirectory(fuzz)
endif()
