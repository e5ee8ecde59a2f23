# libFuzzer target over the deck loader, problem validation and expressions (clang only; the `fuzz` preset).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "HORIZON_BUILD_FUZZ=ON needs clang++ (configure with the `fuzz` preset)")
endif()

# The library again, from the same globbed sources, instrumented for libFuzzer + ASan + UBSan.
set(HORIZON_FUZZ_SAN -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_library(horizon_fuzz_objects OBJECT ${HORIZON_SOURCES})
target_compile_options(horizon_fuzz_objects PRIVATE ${HORIZON_WARNINGS} -fsanitize=fuzzer-no-link ${HORIZON_FUZZ_SAN})
target_include_directories(horizon_fuzz_objects PUBLIC ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(horizon_fuzz_objects PUBLIC horizon_deps)

add_executable(horizon_fuzz_deck fuzz_deck.cpp)
target_compile_options(horizon_fuzz_deck PRIVATE ${HORIZON_WARNINGS} -fsanitize=fuzzer ${HORIZON_FUZZ_SAN})
target_link_options(horizon_fuzz_deck PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_libraries(horizon_fuzz_deck PRIVATE horizon_fuzz_objects)

# Seed corpus: every example deck, flattened to <example>--<file> (copied at configure time).
set(HORIZON_FUZZ_SEEDS ${CMAKE_CURRENT_BINARY_DIR}/seeds)
file(REMOVE_RECURSE ${HORIZON_FUZZ_SEEDS})
file(MAKE_DIRECTORY ${HORIZON_FUZZ_SEEDS} ${CMAKE_CURRENT_BINARY_DIR}/corpus ${CMAKE_CURRENT_BINARY_DIR}/artifacts)
file(GLOB_RECURSE seed_decks CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/examples/deck*.yaml)
foreach(deck ${seed_decks})
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR}/examples ${deck})
  string(REPLACE "/" "--" flat ${rel})
  file(COPY_FILE ${deck} ${HORIZON_FUZZ_SEEDS}/${flat})
endforeach()

set(HORIZON_FUZZ_REGRESSIONS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/regressions)
# (a) every crashing input ever found, plus the seeds, must now run clean.
add_test(NAME fuzz.regression
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_corpus.sh $<TARGET_FILE:horizon_fuzz_deck>
          ${HORIZON_FUZZ_REGRESSIONS} ${HORIZON_FUZZ_SEEDS})
# (b) a bounded fuzzing session from the seeds; new inputs go to build/.../corpus, crashes to artifacts/.
add_test(NAME fuzz.run60
  COMMAND $<TARGET_FILE:horizon_fuzz_deck> -max_total_time=60 -max_len=8192 -timeout=20 -rss_limit_mb=2048
          -print_final_stats=1 -artifact_prefix=${CMAKE_CURRENT_BINARY_DIR}/artifacts/
          ${CMAKE_CURRENT_BINARY_DIR}/corpus ${HORIZON_FUZZ_SEEDS} ${HORIZON_FUZZ_REGRESSIONS})
set_tests_properties(fuzz.regression fuzz.run60 PROPERTIES LABELS fuzz
  ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1;UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
set_tests_properties(fuzz.run60 PROPERTIES TIMEOUT 180)
