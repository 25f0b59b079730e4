# evtraj::scene — scene files (JSON), camera model and the ground-truth trajectory format.
# No physics engine: the renderers and the emulator use it without linking Bullet.
add_library(evtraj_scene
  src/camera.cc
  src/ground_truth.cc
  src/scene_loader.cc
)
add_library(evtraj::scene ALIAS evtraj_scene)
target_include_directories(evtraj_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(evtraj_scene PUBLIC cxx_std_20)
target_link_libraries(evtraj_scene
  PUBLIC evtraj::core Eigen3::Eigen
  PRIVATE nlohmann_json::nlohmann_json evtraj_warnings)

# evtraj::sim — the Bullet world and the dataset generator. Bullet stays private to this target.
add_library(evtraj_sim
  src/dataset.cc
  src/manifest_reader.cc
  src/simulator.cc
)
add_library(evtraj::sim ALIAS evtraj_sim)
target_include_directories(evtraj_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(evtraj_sim PUBLIC cxx_std_20)
target_link_libraries(evtraj_sim
  PUBLIC evtraj::scene evtraj::core
  PRIVATE nlohmann_json::nlohmann_json Threads::Threads evtraj_warnings)
target_compile_definitions(evtraj_sim PRIVATE EVTRAJ_VERSION="${PROJECT_VERSION}")

# Prefer Debian's double-precision Bullet build (libBullet*-float64, BT_USE_DOUBLE_PRECISION):
# positions and impulses in double, like the rest of the pipeline. Otherwise the default build.
set(_evtraj_bullet64_libs)
foreach(_lib BulletDynamics BulletCollision LinearMath)
  find_library(EVTRAJ_${_lib}_FLOAT64 ${_lib}-float64)
  if(EVTRAJ_${_lib}_FLOAT64)
    list(APPEND _evtraj_bullet64_libs ${EVTRAJ_${_lib}_FLOAT64})
  endif()
endforeach()
target_include_directories(evtraj_sim SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
list(LENGTH _evtraj_bullet64_libs _evtraj_bullet64_count)
if(_evtraj_bullet64_count EQUAL 3)
  target_compile_definitions(evtraj_sim PRIVATE BT_USE_DOUBLE_PRECISION)
  target_link_libraries(evtraj_sim PRIVATE ${_evtraj_bullet64_libs})
else()
  target_link_libraries(evtraj_sim PRIVATE ${BULLET_LIBRARIES})
endif()

# code hashes (stage cache keys): the scene/camera library and the simulator
evtraj_code_hash(scene ${CMAKE_CURRENT_SOURCE_DIR}/include/evtraj/scene ${CMAKE_CURRENT_SOURCE_DIR}/src/camera.cc
                 ${CMAKE_CURRENT_SOURCE_DIR}/src/ground_truth.cc ${CMAKE_CURRENT_SOURCE_DIR}/src/json_fields.h
                 ${CMAKE_CURRENT_SOURCE_DIR}/src/scene_loader.cc)
evtraj_code_hash(sim ${CMAKE_CURRENT_SOURCE_DIR}/include/evtraj/sim ${CMAKE_CURRENT_SOURCE_DIR}/src/dataset.cc
                 ${CMAKE_CURRENT_SOURCE_DIR}/src/manifest_reader.cc ${CMAKE_CURRENT_SOURCE_DIR}/src/manifest_reader.h
                 ${CMAKE_CURRENT_SOURCE_DIR}/src/simulator.cc)

# evtraj::calib — real-to-sim calibration (`evtraj calibrate`): the analytic bounce model and its
# Ceres fits. Ceres stays private to this target.
find_package(Ceres REQUIRED)
add_library(evtraj_calib
  src/calibrate.cc
  src/tracker_bias.cc
)
add_library(evtraj::calib ALIAS evtraj_calib)
target_include_directories(evtraj_calib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(evtraj_calib PUBLIC cxx_std_20)
target_link_libraries(evtraj_calib
  PUBLIC evtraj::scene evtraj::core Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE Ceres::ceres evtraj_warnings)
evtraj_code_hash(calib ${CMAKE_CURRENT_SOURCE_DIR}/include/evtraj/calib
                 ${CMAKE_CURRENT_SOURCE_DIR}/src/calibrate.cc ${CMAKE_CURRENT_SOURCE_DIR}/src/tracker_bias.cc)
