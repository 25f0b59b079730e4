# Tests mirror modules: tests/<module>/<file>_test.cc, one executable each, built by evtraj_test().
find_package(GTest REQUIRED)
include(GoogleTest)

# evtraj_test(<module>/<name> LIBS ...): builds tests/<module>/<name>_test.cc, registers its cases
# with ctest (label = module), and runs them from the source dir so relative paths to
# tests/data/ and ../shared/ work.
function(evtraj_test path)
  cmake_parse_arguments(ARG "" "" "LIBS;LABELS" ${ARGN})
  string(REPLACE "/" "_" target "${path}_test")
  add_executable(${target} ${path}_test.cc)
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main evtraj_warnings)
  target_compile_definitions(${target} PRIVATE
    EVTRAJ_SOURCE_DIR="${PROJECT_SOURCE_DIR}" EVTRAJ_SHARED_DIR="${EVTRAJ_SHARED_DIR}")
  get_filename_component(module "${path}" DIRECTORY)
  set(env "")
  if(EVTRAJ_SANITIZE)
    # Mesa's OSMesa leaks driver-global allocations at exit: not ours to free (tests/lsan.supp).
    set(env ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  endif()
  gtest_discover_tests(${target} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    PROPERTIES LABELS "${module};${ARG_LABELS}" ${env} DISCOVERY_TIMEOUT 60)
endfunction()

# core: foundations
evtraj_test(core/rng LIBS evtraj::core)
evtraj_test(core/parallel_for LIBS evtraj::core)
evtraj_test(core/event LIBS evtraj::core)
evtraj_test(core/track LIBS evtraj::core)
evtraj_test(core/atomic_file LIBS evtraj::core)
evtraj_test(core/metrics LIBS evtraj::core)
evtraj_test(core/baselines LIBS evtraj::core)
evtraj_test(core/quantile LIBS evtraj::core)
evtraj_test(core/stats LIBS evtraj::core)

# core: event files
evtraj_test(core/event_file_recorded LIBS evtraj::core)
evtraj_test(core/event_file_roundtrip LIBS evtraj::core)
evtraj_test(core/event_file_errors LIBS evtraj::core)
# libFuzzer targets for the event-file readers (scripts/fuzz.sh).
if(EVTRAJ_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# core: tracker, samplers, windows
evtraj_test(core/tracker LIBS evtraj::core)
evtraj_test(core/com_tracker LIBS evtraj::core)
evtraj_test(core/track_stats LIBS evtraj::core)
evtraj_test(core/tracker_recorded LIBS evtraj::core)
evtraj_test(core/sampler LIBS evtraj::core)
evtraj_test(core/windows LIBS evtraj::core)
evtraj_test(core/track_shape LIBS evtraj::core)
evtraj_test(core/track_fidelity LIBS evtraj::core)
evtraj_test(core/recorded LIBS evtraj::core)
evtraj_test(core/rates LIBS evtraj::core)

# core: LSTM
evtraj_test(core/lstm_golden LIBS evtraj::core)
evtraj_test(core/lstm_gradient LIBS evtraj::core)
evtraj_test(core/lstm_train LIBS evtraj::core)
evtraj_test(core/lstm_model_file LIBS evtraj::core)
evtraj_test(core/lstm_predictor LIBS evtraj::core)
# core: end-point prediction (issue 16)
evtraj_test(core/endpoint_metrics LIBS evtraj::core)
evtraj_test(core/endpoint_net LIBS evtraj::core)
evtraj_test(core/endpoint_predictor LIBS evtraj::core)

# sim: scenes, camera, simulator
evtraj_test(sim/camera LIBS evtraj::scene)
evtraj_test(sim/scene_loader LIBS evtraj::scene)
evtraj_test(sim/ground_truth LIBS evtraj::scene)
evtraj_test(sim/simulator LIBS evtraj::sim)
evtraj_test(sim/dataset LIBS evtraj::sim)
evtraj_test(sim/calibrate LIBS evtraj::calib evtraj::sim)
evtraj_test(sim/fitted_throws LIBS evtraj::calib evtraj::sim)
evtraj_test(sim/release LIBS evtraj::sim)
evtraj_test(sim/arc_acceleration LIBS evtraj::sim)

# emulator
evtraj_test(emulator/pixel_model LIBS evtraj::pixel_model)
evtraj_test(emulator/renderer LIBS evtraj::render evtraj::sim)
evtraj_test(emulator/emulation LIBS evtraj::emulator evtraj::sim)
evtraj_test(emulator/clock_jitter LIBS evtraj::emulator evtraj::sim)
evtraj_test(emulator/threshold_spread LIBS evtraj::emulator evtraj::sim)
evtraj_test(emulator/tracker_on_emulated LIBS evtraj::emulator evtraj::sim)

# bench / end to end
evtraj_test(bench/plot LIBS evtraj::plot OpenCV::imgcodecs OpenCV::imgproc OpenCV::core)
evtraj_test(bench/cache LIBS evtraj::study)
evtraj_test(bench/config LIBS evtraj::study)
evtraj_test(bench/regression LIBS evtraj::study_driver)
evtraj_test(bench/study_results LIBS evtraj::study_driver)
evtraj_test(bench/study LIBS evtraj::study_driver)
evtraj_test(bench/plan LIBS evtraj::study_driver)
evtraj_test(bench/stage_key LIBS evtraj::study_driver)
target_include_directories(bench_stage_key_test PRIVATE ${PROJECT_SOURCE_DIR}/bench/study/src)
evtraj_test(bench/pause_pretrain LIBS evtraj::study_driver)
target_include_directories(bench_pause_pretrain_test PRIVATE ${PROJECT_SOURCE_DIR}/bench/study/src)
evtraj_test(bench/tracker_bias_apply LIBS evtraj::study_driver evtraj::calib)
target_include_directories(bench_tracker_bias_apply_test PRIVATE ${PROJECT_SOURCE_DIR}/bench/study/src)
evtraj_test(bench/aggregate LIBS evtraj::study_driver)
target_include_directories(bench_aggregate_test PRIVATE ${PROJECT_SOURCE_DIR}/bench/study/src)
evtraj_test(bench/compare_rows LIBS evtraj::study_driver)
add_test(NAME bench_compare_cli
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/bench/compare_cli_test.sh $<TARGET_FILE:evtraj>)
set_tests_properties(bench_compare_cli PROPERTIES LABELS "bench")
add_test(NAME bench_baseline_cli
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/bench/baseline_cli_test.sh $<TARGET_FILE:evtraj>)
set_tests_properties(bench_baseline_cli PROPERTIES LABELS "bench")
add_test(NAME bench_endpoint_cli
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/bench/endpoint_cli_test.sh $<TARGET_FILE:evtraj>)
set_tests_properties(bench_endpoint_cli PROPERTIES LABELS "bench")

# The CI regression of RMSE: the `ci` study end to end (simulate, emulate, track, sample, train,
# evaluate), compared with the committed baseline. Refresh deliberately with
#   build/bench/evtraj bench --config bench/ci.json --write-baseline results/ci/baseline.json
# The baseline holds the release build's figures. The sanitizer build (-O2, instrumented) rounds
# differently and 15 epochs of training amplify that (D = 8 px: 9.43 against 6.52 px), so there
# the study runs unchecked: what it tests there is memory and undefined behaviour end to end.
set(ci_check --check results/ci/baseline.json)
if(EVTRAJ_SANITIZE)
  set(ci_check)
endif()
add_test(NAME bench_ci_regression
  COMMAND evtraj bench --config bench/ci.json --cache ${CMAKE_BINARY_DIR}/ci-cache
          --out ${CMAKE_BINARY_DIR}/ci-results ${ci_check} --quiet
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(bench_ci_regression PROPERTIES LABELS "bench;ci" TIMEOUT 1800)

# The ci study through a real single-node Slurm cluster (tests/slurm/); skipped (77) when the
# cluster cannot start. .ci/run installs slurm-wlm and munge.
add_test(NAME slurm_ci_study
  COMMAND bash ${PROJECT_SOURCE_DIR}/tests/slurm/slurm_study_test.sh $<TARGET_FILE:evtraj>
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
# Two ci studies (local and through Slurm): ≈ 3 min in the release build, ≥ 25 min each under
# the sanitizers.
set(slurm_timeout 2400)
if(EVTRAJ_SANITIZE)
  set(slurm_timeout 7200)
endif()
set_tests_properties(slurm_ci_study PROPERTIES LABELS "slurm" SKIP_RETURN_CODE 77
                                               TIMEOUT ${slurm_timeout})

# The bad-input catalogue (tests/data/bad_inputs/catalogue.txt) through the evtraj program.
evtraj_test(bench/bad_input LIBS evtraj::core)
target_compile_definitions(bench_bad_input_test PRIVATE EVTRAJ_BINARY="$<TARGET_FILE:evtraj>")
add_dependencies(bench_bad_input_test evtraj)

# Three `evtraj bench` runs at once on one --cache (two on one --out): same figures, each stage
# computed once.
evtraj_test(bench/concurrent_bench LIBS evtraj::core nlohmann_json::nlohmann_json)
target_compile_definitions(bench_concurrent_bench_test PRIVATE EVTRAJ_BINARY="$<TARGET_FILE:evtraj>")
add_dependencies(bench_concurrent_bench_test evtraj)

# Footage in (`emulate --frames/--video`) through the dlopen'ed OpenCV I/O module.
evtraj_test(emulator/video_input LIBS evtraj::emulator evtraj::image_io OpenCV::imgproc OpenCV::core)

# `evtraj --version`, `--help`, `info` load no renderer, image codec or video library.
evtraj_test(bench/startup LIBS evtraj::core evtraj::image_io)
target_compile_definitions(bench_startup_test PRIVATE EVTRAJ_BINARY="$<TARGET_FILE:evtraj>")
add_dependencies(bench_startup_test evtraj)

# The open benchmark: .npz files (NumPy checks skipped without python3-numpy), and export ->
# predict -> score through the evtraj program and the example predictors.
evtraj_test(core/npz LIBS evtraj::core)
evtraj_test(bench/open_bench LIBS evtraj::core)
target_compile_definitions(bench_open_bench_test PRIVATE EVTRAJ_BINARY="$<TARGET_FILE:evtraj>"
  EVTRAJ_EXAMPLE_BINARY="$<TARGET_FILE:evtraj_example_const_accel>")
add_dependencies(bench_open_bench_test evtraj evtraj_example_const_accel)

# The fidelity table's diagnoses (issue 13): analytic tracks with known causes.
evtraj_test(bench/fidelity_diagnosis LIBS evtraj::study_driver)
# Which recorded throws the synthetic-only model loses on: rank statistics against closed forms.
evtraj_test(bench/excess_by_throw LIBS evtraj::study_driver)

# issue 15: the region path writes the reference path's events
evtraj_test(emulator/identical_events LIBS evtraj::emulator evtraj::sim)
