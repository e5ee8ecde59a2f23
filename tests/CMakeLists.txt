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

foreach(kind unit regression convergence slow)
  horizon_test_kind(${kind})
endforeach()

# Big studies (label slow, excluded from the default suite): the GeometrySlow.* cases of the convergence tests,
# which skip unless HORIZON_SLOW is set (docs/geometry.md).
if(TARGET horizon_convergence_tests)
  add_test(NAME slow.geometry COMMAND horizon_convergence_tests --gtest_filter=GeometrySlow.*)
  set_tests_properties(slow.geometry PROPERTIES LABELS "slow" TIMEOUT 3600
                       ENVIRONMENT "HORIZON_SLOW=1;OMP_WAIT_POLICY=passive")
endif()

# CLI contract tests: each tests/cli/*.sh gets the horizon binary and a scratch directory.
file(GLOB cli_scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(script ${cli_scripts})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME cli.${name}
    COMMAND bash ${script} $<TARGET_FILE:horizon> ${CMAKE_CURRENT_BINARY_DIR}/cli-scratch/${name} ${PROJECT_SOURCE_DIR})
  set_tests_properties(cli.${name} PROPERTIES LABELS "cli" ENVIRONMENT "OMP_WAIT_POLICY=passive" SKIP_RETURN_CODE 77)
endforeach()

# libFuzzer deck target (label fuzz): clang only, see tests/fuzz/CMakeLists.txt and docs/reliability.md.
if(HORIZON_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# GPU tests (label gpu), CUDA builds only: one executable with its own main, which exits 77 (ctest: Skipped)
# when no CUDA device is usable, so the CUDA build's ctest is green on a machine without a GPU.
if(HORIZON_ENABLE_CUDA)
  file(GLOB gpu_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/gpu/*.cpp)
  add_executable(horizon_gpu_tests ${gpu_srcs})
  target_compile_options(horizon_gpu_tests PRIVATE ${HORIZON_WARNINGS})
  target_compile_definitions(horizon_gpu_tests PRIVATE HORIZON_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(horizon_gpu_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(horizon_gpu_tests PRIVATE horizon::horizon GTest::gtest)
  # gpu.backend: diffusion's device engine; gpu.mechanics-convolution: the cuFFT convolution against serial FFTW;
  # gpu.mechanics: the mechanics operator and the glass-branching example, cpu vs cuda (tests/gpu/test_gpu_mechanics.cpp).
  add_test(NAME gpu.backend COMMAND horizon_gpu_tests --gtest_filter=-GpuConvolution.*:GpuMechanics.*)
  add_test(NAME gpu.mechanics-convolution COMMAND horizon_gpu_tests --gtest_filter=GpuConvolution.*)
  add_test(NAME gpu.mechanics COMMAND horizon_gpu_tests --gtest_filter=GpuMechanics.*)
  set_tests_properties(gpu.backend gpu.mechanics-convolution gpu.mechanics PROPERTIES LABELS "gpu" SKIP_RETURN_CODE 77
                       TIMEOUT 900 ENVIRONMENT "OMP_WAIT_POLICY=passive")
endif()

# MPI tests (label mpi), MPI builds only: tests/mpi/mpi_backend.sh runs the examples serially and on P = 1..4 ranks
# (mpirun --oversubscribe --allow-run-as-root) and compares the HDF5 outputs with the h5_compare helper.
if(HORIZON_ENABLE_MPI)
  add_executable(horizon_h5_compare mpi/h5_compare.cpp)
  target_compile_options(horizon_h5_compare PRIVATE ${HORIZON_WARNINGS})
  target_link_libraries(horizon_h5_compare PRIVATE horizon_deps)
  foreach(case 3d 3d-rk4 3d-quarter 2d 2d-faces 2d-faces-vp 2d-faces-exponential restart)
    add_test(NAME mpi.${case}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_backend.sh $<TARGET_FILE:horizon>
              ${CMAKE_CURRENT_BINARY_DIR}/mpi-scratch/${case} ${PROJECT_SOURCE_DIR} $<TARGET_FILE:horizon_h5_compare> ${case})
    set_tests_properties(mpi.${case} PROPERTIES LABELS "mpi" TIMEOUT 600 ENVIRONMENT "OMP_WAIT_POLICY=passive")
  endforeach()
  foreach(case pitting-euler pitting-rkl2 uniform restart)
    add_test(NAME mpi.corrosion-${case}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/corrosion_mpi.sh $<TARGET_FILE:horizon>
              ${CMAKE_CURRENT_BINARY_DIR}/mpi-scratch/corrosion-${case} ${PROJECT_SOURCE_DIR} $<TARGET_FILE:horizon_h5_compare> ${case})
    set_tests_properties(mpi.corrosion-${case} PROPERTIES LABELS "mpi" TIMEOUT 600 ENVIRONMENT "OMP_WAIT_POLICY=passive")
  endforeach()
  add_test(NAME mpi.mechanics
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mechanics_mpi.sh $<TARGET_FILE:horizon>
            ${CMAKE_CURRENT_BINARY_DIR}/mpi-scratch/mechanics ${PROJECT_SOURCE_DIR} $<TARGET_FILE:horizon_h5_compare>)
  set_tests_properties(mpi.mechanics PROPERTIES LABELS "mpi" TIMEOUT 600 ENVIRONMENT "OMP_WAIT_POLICY=passive")
endif()
