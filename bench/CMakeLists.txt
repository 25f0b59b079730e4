# The evtraj command-line program: one subcommand per stage. Only bench/ knows every stage.
add_executable(evtraj
  app/main.cc
  app/cmd_simulate.cc
  app/cmd_emulate.cc
  app/cmd_info.cc
  app/cmd_convert.cc
  app/cmd_track.cc
  app/cmd_sample.cc
  app/cmd_train.cc
  app/cmd_evaluate.cc
  app/cmd_baseline.cc
  app/cmd_predict.cc
  app/cmd_predict_endpoint.cc
  app/cmd_bench.cc
  app/cmd_calibrate.cc
  app/cmd_export.cc
  app/cmd_score.cc
  app/cmd_compare.cc
  app/predict_modes.cc
)
target_include_directories(evtraj PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(evtraj PRIVATE evtraj::core CLI11::CLI11 evtraj_warnings)
target_link_libraries(evtraj PRIVATE evtraj::sim evtraj::calib)
target_link_libraries(evtraj PRIVATE evtraj::emulator)
target_compile_definitions(evtraj PRIVATE EVTRAJ_VERSION="${PROJECT_VERSION}"
  EVTRAJ_DEFAULT_SHARED_DIR="${EVTRAJ_SHARED_DIR}")

# plots: PNG line plots and the space-time trajectory plot (OpenCV drawing, kept private).
add_library(evtraj_plot
  plot/src/canvas.cc
  plot/src/line_plot.cc
  plot/src/ticks.cc
  plot/src/trajectory_plot.cc
)
add_library(evtraj::plot ALIAS evtraj_plot)
target_include_directories(evtraj_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/plot/include)
target_compile_features(evtraj_plot PUBLIC cxx_std_20)
target_link_libraries(evtraj_plot
  PUBLIC evtraj::core
  PRIVATE evtraj::image_io OpenCV::core OpenCV::imgproc evtraj_warnings)

# study: the stage cache, bench configs and code hashes the study driver is built on.
# each stage's own source is part of its key (stage_util.cc: KeyOf lists them per stage)
evtraj_code_hash(stage_data ${CMAKE_CURRENT_SOURCE_DIR}/study/src/data_stages.cc)
evtraj_code_hash(stage_windows ${CMAKE_CURRENT_SOURCE_DIR}/study/src/run_windows.cc
                 ${CMAKE_CURRENT_SOURCE_DIR}/study/src/stages.h)
evtraj_code_hash(stage_learn ${CMAKE_CURRENT_SOURCE_DIR}/study/src/learn_stages.cc
                 ${CMAKE_CURRENT_SOURCE_DIR}/study/src/score.cc)
evtraj_code_hash(stage_endpoint ${CMAKE_CURRENT_SOURCE_DIR}/study/src/endpoint_stages.cc)
evtraj_code_hash(stage_pretrain ${CMAKE_CURRENT_SOURCE_DIR}/study/src/pause_pretrain.cc
                 ${CMAKE_CURRENT_SOURCE_DIR}/study/src/pause_pretrain.h)
evtraj_code_hash(stage_tracker_bias ${CMAKE_CURRENT_SOURCE_DIR}/study/src/tracker_bias_apply.cc)
evtraj_code_hash_generate(${CMAKE_CURRENT_BINARY_DIR}/code_hash_table.cc)
add_custom_target(evtraj_build_info
  COMMAND ${CMAKE_COMMAND} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/build_info.cc -DROOT=${PROJECT_SOURCE_DIR}
          -DVERSION=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/build_info_write.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/build_info.cc
  COMMENT "Recording the program version and git commit"
  VERBATIM)
add_library(evtraj_study
  study/src/cache.cc
  study/src/code_hash.cc
  study/src/config.cc
  study/src/options_json.cc
  study/src/recorded_lists.cc
  ${CMAKE_CURRENT_BINARY_DIR}/code_hash_table.cc
  ${CMAKE_CURRENT_BINARY_DIR}/build_info.cc
)
add_dependencies(evtraj_study evtraj_build_info)
add_library(evtraj::study ALIAS evtraj_study)
target_include_directories(evtraj_study PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/study/include)
target_compile_features(evtraj_study PUBLIC cxx_std_20)
target_link_libraries(evtraj_study PUBLIC evtraj::core evtraj::emulator PRIVATE evtraj_warnings)

# study driver: the whole pipeline of `evtraj bench` (knows every stage), report and plots.
add_library(evtraj_study_driver
  study/src/aggregate.cc
  study/src/regression.cc
  study/src/report.cc
  study/src/study_results.cc
  study/src/plan.cc
  study/src/slurm.cc
  study/src/data_stages.cc
  study/src/learn_stages.cc
  study/src/pause_pretrain.cc
  study/src/run_windows.cc
  study/src/stage_util.cc
  study/src/study.cc
  study/src/compare_rows.cc
  study/src/sim_to_real.cc
  study/src/score.cc
  study/src/export.cc
  study/src/open_score.cc
  study/src/online_replay.cc
  study/src/endpoint_stages.cc
  study/src/endpoint_report.cc
  study/src/fidelity_diagnosis.cc
  study/src/excess_by_throw.cc
  study/src/tracker_bias_apply.cc
)
add_library(evtraj::study_driver ALIAS evtraj_study_driver)
target_include_directories(evtraj_study_driver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/study/include)
target_link_libraries(evtraj_study_driver
  PUBLIC evtraj::study evtraj::core
  PRIVATE evtraj::sim evtraj::calib evtraj::emulator evtraj::plot evtraj_warnings)
target_link_libraries(evtraj PRIVATE evtraj::study_driver)

if(EVTRAJ_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  # sim: default-scene trajectories simulated per second, one thread
  add_executable(evtraj_bench_sim micro/sim_benchmark.cc)
  target_link_libraries(evtraj_bench_sim PRIVATE evtraj::sim benchmark::benchmark evtraj_warnings)
  target_compile_definitions(evtraj_bench_sim PRIVATE EVTRAJ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # event files: events/s written and read per format
  add_executable(evtraj_bench_io micro/event_file_benchmark.cc)
  target_link_libraries(evtraj_bench_io PRIVATE evtraj::core benchmark::benchmark evtraj_warnings)
  target_compile_definitions(evtraj_bench_io PRIVATE EVTRAJ_SHARED_DIR="${EVTRAJ_SHARED_DIR}")
  # tracker: events tracked per second; samplers: tracker points per second
  add_executable(evtraj_bench_track micro/tracker_benchmark.cc)
  target_link_libraries(evtraj_bench_track PRIVATE evtraj::core benchmark::benchmark evtraj_warnings)
  # LSTM: training windows/s (1 and 2 threads), GFLOP/s, asynchronous query latency
  add_executable(evtraj_bench_lstm micro/lstm_benchmark.cc)
  target_link_libraries(evtraj_bench_lstm PRIVATE evtraj::core benchmark::benchmark evtraj_warnings)
  # end point: latency of one end-point query (direct, seq2seq rollout, ballistic), one thread
  add_executable(evtraj_bench_endpoint micro/endpoint_benchmark.cc)
  target_link_libraries(evtraj_bench_endpoint PRIVATE evtraj::core benchmark::benchmark evtraj_warnings)
  # emulator: frames rendered/s, pixel-model frames/s and events/s, simulate->render->emulate chain
  add_executable(evtraj_bench_emulator micro/emulator_benchmark.cc)
  target_link_libraries(evtraj_bench_emulator PRIVATE evtraj::emulator evtraj::sim benchmark::benchmark evtraj_warnings)
  target_compile_definitions(evtraj_bench_emulator PRIVATE EVTRAJ_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # open benchmark: .npz bytes/s encoded (with CRC-32) and decoded
  add_executable(evtraj_bench_npz micro/npz_benchmark.cc)
  target_link_libraries(evtraj_bench_npz PRIVATE evtraj::core benchmark::benchmark evtraj_warnings)
endif()
