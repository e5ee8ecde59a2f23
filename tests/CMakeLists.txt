# Test suite: one GoogleTest executable per kind (label = kind), plus CLI scripts; all registered in ctest.
find_package(GTest REQUIRED)
include(GoogleTest)

function(horizon_test_kind kind)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*.cpp)
  if(NOT srcs)
    return()
  endif()
  add_executable(horizon_${kind}_tests ${srcs})
  target_compile_options(horizon_${kind}_tests PRIVATE ${HORIZON_WARNINGS})
  target_compile_definitions(horizon_${kind}_tests PRIVATE
    HORIZON_SOURCE_DIR="${PROJECT_SOURCE_DIR}" HORIZON_BINARY="$<TARGET_FILE:horizon>")
  target_include_directories(horizon_${kind}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(horizon_${kind}_tests PRIVATE horizon::horizon GTest::gtest_main)
  add_dependencies(horizon_${kind}_tests horizon)
  gtest_discover_tests(horizon_${kind}_tests
    PROPERTIES LABELS ${kind} ENVIRONMENT "OMP_WAIT_POLICY=passive"
    DISCOVERY_TIMEOUT 60)
endfunction()

foreach(kind unit regression convergence)
  horizon_test_kind(${kind})
endforeach()

# CLI contract tests: each tests/cli/*.sh gets the horizon binary and a scratch directory.
file(GLOB cli_scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(script ${cli_scripts})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli.${name}
    COMMAND bash ${script} $<TARGET_FILE:horizon> ${CMAKE_CURRENT_BINARY_DIR}/cli-scratch/${name} ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.${name} PROPERTIES LABELS "cli" ENVIRONMENT "OMP_WAIT_POLICY=passive")
endforeach()
