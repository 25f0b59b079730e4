# evtraj::core — the bottom of the module graph, in four libraries that depend on each other in one
# direction only: util <- events <- track <- learn. Depends on no other evtraj module, no Bullet,
# no GL. Headers live in include/evtraj/core/<group>/, sources in src/<group>/.

# evtraj_core_group(<group> DEPS ... SOURCES ...): one static library per folder.
function(evtraj_core_group group)
  cmake_parse_arguments(ARG "" "" "DEPS;SOURCES" ${ARGN})
  set(target evtraj_core_${group})
  add_library(${target} STATIC ${ARG_SOURCES})
  add_library(evtraj::core_${group} ALIAS ${target})
  target_include_directories(${target} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE evtraj_warnings)
  # the group's code hash (stage cache keys): its public headers and its sources
  evtraj_code_hash(core_${group} ${CMAKE_CURRENT_SOURCE_DIR}/include/evtraj/core/${group}
                   ${CMAKE_CURRENT_SOURCE_DIR}/src/${group})
endfunction()

# Foundations: errors, atomic files, hashes, progress, seeded RNG, parallel loops, JSON fields,
# statistics helpers.
evtraj_core_group(util
  DEPS Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads
  SOURCES
    src/util/atomic_file.cc
    src/util/hash.cc
    src/util/json.cc
    src/util/json_fields.cc
    src/util/ks_test.cc
    src/util/npz.cc
    src/util/parallel_for.cc
    src/util/progress.cc
    src/util/quantile.cc
)

# Event packets and event files: .dat, EVT 2.0/3.0 .raw, text.
evtraj_core_group(events
  DEPS evtraj::core_util
  SOURCES
    src/events/chunked_file.cc
    src/events/dat.cc
    src/events/decoder.cc
    src/events/event.cc
    src/events/event_file.cc
    src/events/evt2.cc
    src/events/evt3.cc
    src/events/npy.cc
    src/events/text.cc
)

# Trajectories, the ROI and centre-of-mass trackers, samplers, rates, recorded trajectories, trajectory shape.
evtraj_core_group(track
  DEPS evtraj::core_events
  SOURCES
    src/track/com_tracker.cc
    src/track/fidelity_table.cc
    src/track/rates.cc
    src/track/recorded.cc
    src/track/sampler.cc
    src/track/track.cc
    src/track/track_fidelity.cc
    src/track/track_shape.cc
    src/track/track_stats.cc
    src/track/tracker.cc
)

# Windows, the seq2seq LSTM, Adam, training, inference, model files, baselines, metrics.
set(EVTRAJ_CORE_LEARN_SOURCES
  src/learn/adam.cc
  src/learn/async_predictor.cc
  src/learn/baselines.cc
  src/learn/metrics.cc
  src/learn/model_file.cc
  src/learn/predictor.cc
  src/learn/seq2seq.cc
  src/learn/seq2seq_net.cc
  src/learn/stats.cc
  src/learn/trainer.cc
  src/learn/windows.cc
)
evtraj_core_group(learn DEPS evtraj::core_track SOURCES ${EVTRAJ_CORE_LEARN_SOURCES})
# GCC 12 reports false -Wmaybe-uninitialized inside Eigen's inlined AVX-512 packing kernels.
set_source_files_properties(${EVTRAJ_CORE_LEARN_SOURCES} PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

# The whole of core, for the modules and programs that use all of it.
add_library(evtraj_core INTERFACE)
add_library(evtraj::core ALIAS evtraj_core)
target_link_libraries(evtraj_core INTERFACE evtraj::core_learn)
