find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/<module>/<label>_<name>.cpp is one executable <module>_<name>, linked to its
# module, with the CTest label <label> (unit, validation, validation-long, regression).
# validation-long tests are left out of `make test` and run by `make validate`.
file(GLOB_RECURSE test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp)
foreach(source IN LISTS test_sources)
  get_filename_component(module ${source} DIRECTORY)
  get_filename_component(module ${module} NAME)
  get_filename_component(stem ${source} NAME_WE)
  if(module STREQUAL "support")
    continue()
  endif()
  string(REGEX MATCH "^(unit|validation_long|validation|regression)_" prefix ${stem})
  if(NOT prefix)
    message(FATAL_ERROR "test file ${source} must start with unit_, validation_, "
                        "validation_long_ or regression_")
  endif()
  string(REGEX REPLACE "_$" "" label ${prefix})
  string(REPLACE "validation_long" "validation-long" label ${label})
  set(target test_${module}_${stem})
  add_executable(${target} ${source})
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(module STREQUAL "app")
    target_link_libraries(${target} PRIVATE fibershear_lib GTest::gtest_main fibershear_warnings)
    target_compile_definitions(${target} PRIVATE
        FIBERSHEAR_EXE="$<TARGET_FILE:fibershear>"
        FIBERSHEAR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    add_dependencies(${target} fibershear)
  else()
    # Validation and regression tests drive their module in a real flow, so they also link
    # the flow solver.
    set(extra "")
    if(NOT label STREQUAL "unit")
      set(extra fibershear_fluid)
    endif()
    target_link_libraries(${target} PRIVATE fibershear_${module} ${extra} GTest::gtest_main
                          fibershear_warnings)
  endif()
  gtest_discover_tests(${target} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endforeach()

# The report generator (tools/report.py, standard library only): its fits on synthetic
# results, and a run over the committed results/ that must fill docs/reproduction.in.md. The
# studies' fits go through `fibershear fit`, so the test runs the executable just built.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME tools.report COMMAND ${Python3_EXECUTABLE}
                                     ${CMAKE_CURRENT_SOURCE_DIR}/tools/report_test.py -v)
  set_tests_properties(tools.report PROPERTIES LABELS unit
                       ENVIRONMENT "FIBERSHEAR=$<TARGET_FILE:fibershear>")
else()
  message(WARNING "no Python 3 interpreter: the tools.report test is not registered")
endif()
