# The emulator: a GL-free pixel model, the renderers (OSMesa and analytic) and the emulation
# pipeline that turns simulated trajectories (or videos) into event files.

# evtraj::pixel_model — v2e-style DVS/ATIS pixel model. Links no GL.
add_library(evtraj_pixel_model
  src/pixel_model.cc
  src/worker_pool.cc
)
add_library(evtraj::pixel_model ALIAS evtraj_pixel_model)
target_include_directories(evtraj_pixel_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(evtraj_pixel_model PUBLIC cxx_std_20)
target_link_libraries(evtraj_pixel_model
  PUBLIC evtraj::core
  PRIVATE Threads::Threads evtraj_warnings)

# evtraj::render — the OSMesa off-screen renderer and the analytic (ray-cast) renderer.
# OSMesa stays private to this target.
add_library(evtraj_render
  src/analytic_renderer.cc
  src/osmesa_renderer.cc
  src/renderer.cc
)
add_library(evtraj::render ALIAS evtraj_render)
target_include_directories(evtraj_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(evtraj_render PUBLIC cxx_std_20)
target_link_libraries(evtraj_render
  PUBLIC evtraj::scene
  PRIVATE PkgConfig::OSMesa evtraj_warnings)
