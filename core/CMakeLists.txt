# evtraj::core — the bottom of the module graph: events and event files, trajectories, tracker,
# samplers, windows, the LSTM and metrics. Depends on no other evtraj module, no Bullet, no GL.

# Common foundations.
set(EVTRAJ_CORE_BASE_SOURCES
  src/atomic_file.cc
  src/baselines.cc
  src/event.cc
  src/hash.cc
  src/metrics.cc
  src/progress.cc
  src/track.cc
)

# Event files: .dat, EVT 2.0/3.0 .raw, text (emulator + recorded-data issues).
set(EVTRAJ_CORE_IO_SOURCES
  src/io/chunked_file.cc
  src/io/dat.cc
  src/io/decoder.cc
  src/io/event_file.cc
  src/io/evt2.cc
  src/io/evt3.cc
  src/io/text.cc
)

# Tracker, samplers, windows, rates (tracker/sampler issue).
set(EVTRAJ_CORE_TRACK_SOURCES
  src/rates.cc
  src/recorded.cc
  src/sampler.cc
  src/track_shape.cc
  src/tracker.cc
  src/windows.cc
)

# Seq2seq LSTM, training, inference, metrics (LSTM issue).
set(EVTRAJ_CORE_LSTM_SOURCES
  src/adam.cc
  src/async_predictor.cc
  src/model_file.cc
  src/predictor.cc
  src/seq2seq.cc
  src/seq2seq_net.cc
  src/trainer.cc
)
# GCC 12 reports false -Wmaybe-uninitialized inside Eigen's inlined AVX-512 packing kernels.
set_source_files_properties(${EVTRAJ_CORE_LSTM_SOURCES} PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

add_library(evtraj_core
  ${EVTRAJ_CORE_BASE_SOURCES}
  ${EVTRAJ_CORE_IO_SOURCES}
  ${EVTRAJ_CORE_TRACK_SOURCES}
  ${EVTRAJ_CORE_LSTM_SOURCES}
)
add_library(evtraj::core ALIAS evtraj_core)
target_include_directories(evtraj_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(evtraj_core PUBLIC cxx_std_20)
target_link_libraries(evtraj_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE evtraj_warnings)
