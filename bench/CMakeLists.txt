# Benchmarks (Google Benchmark micro-benchmarks of the operator pieces); `make bench` builds and runs them with the macro benchmarks.
find_package(benchmark REQUIRED)
file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(bench_srcs)
  add_executable(horizon_bench ${bench_srcs})
  target_compile_options(horizon_bench PRIVATE ${HORIZON_WARNINGS})
  target_link_libraries(horizon_bench PRIVATE horizon::horizon benchmark::benchmark)
  target_compile_definitions(horizon_bench PRIVATE HORIZON_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
# The corrosion step against the raw FFT pairs of its grid, side by side (docs/benchmarks.md, `make bench-corrosion`).
add_executable(horizon_corrosion_bench ${CMAKE_CURRENT_SOURCE_DIR}/corrosion/corrosion_step.cpp)
target_compile_options(horizon_corrosion_bench PRIVATE ${HORIZON_WARNINGS})
target_compile_definitions(horizon_corrosion_bench PRIVATE HORIZON_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(horizon_corrosion_bench PRIVATE horizon::horizon)
