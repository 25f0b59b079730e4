# evtraj::scene — scene files (JSON), camera model and the ground-truth trajectory format.
# No physics engine: the renderers and the emulator use it without linking Bullet.
add_library(evtraj_scene
  src/camera.cc
)
add_library(evtraj::scene ALIAS evtraj_scene)
target_include_directories(evtraj_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(evtraj_scene PUBLIC cxx_std_20)
target_link_libraries(evtraj_scene
  PUBLIC evtraj::core Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json evtraj_warnings)

# evtraj::sim — the Bullet world and the dataset generator. Bullet stays private to this target.
