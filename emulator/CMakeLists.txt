# The emulator: a GL-free pixel model, the renderers (OSMesa and analytic) and the emulation
# pipeline that turns simulated trajectories (or videos) into event files.

# evtraj::pixel_model — v2e-style DVS/ATIS pixel model. Links no GL.
add_library(evtraj_pixel_model
  src/pixel_model.cc
)
add_library(evtraj::pixel_model ALIAS evtraj_pixel_model)
target_include_directories(evtraj_pixel_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(evtraj_pixel_model PUBLIC cxx_std_20)
target_link_libraries(evtraj_pixel_model
  PUBLIC evtraj::core
  PRIVATE Threads::Threads evtraj_warnings)

# libevtraj_osmesa.so — the OSMesa drawing code, a module loaded (dlopen) by OsmesaRenderer when
# rendering starts, so that programs that do not render never load OSMesa and LLVM. Built beside
# the evtraj program; only its C entry point is exported. Links OSMesa and nothing of ours.
add_library(evtraj_osmesa MODULE src/osmesa_module.cc)
target_include_directories(evtraj_osmesa PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${PROJECT_SOURCE_DIR}/sim/include ${PROJECT_SOURCE_DIR}/core/include)
target_compile_features(evtraj_osmesa PRIVATE cxx_std_20)
target_link_libraries(evtraj_osmesa PRIVATE Eigen3::Eigen PkgConfig::OSMesa evtraj_warnings)
set_target_properties(evtraj_osmesa PROPERTIES
  OUTPUT_NAME evtraj_osmesa
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

# evtraj::render — the OSMesa renderer (through the module) and the analytic (ray-cast)
# renderer. Links no GL.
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
  PRIVATE ${CMAKE_DL_LIBS} evtraj_warnings)
target_compile_definitions(evtraj_render PRIVATE
  EVTRAJ_OSMESA_MODULE_BUILD_PATH="$<TARGET_FILE:evtraj_osmesa>")
# whatever links the renderer gets the module built
add_dependencies(evtraj_render evtraj_osmesa)

# libevtraj_opencv_io.so — OpenCV's imgcodecs and videoio (with ffmpeg, GDAL, ...: ~240 shared
# libraries), a module loaded (dlopen) by the first image or video read or write, so that programs
# that only handle events, tracks and models start without them. Built beside the evtraj program.
add_library(evtraj_opencv_io MODULE src/opencv_io_module.cc)
target_compile_features(evtraj_opencv_io PRIVATE cxx_std_20)
target_link_libraries(evtraj_opencv_io PRIVATE OpenCV::videoio OpenCV::imgcodecs OpenCV::core
  evtraj_warnings)
set_target_properties(evtraj_opencv_io PROPERTIES
  OUTPUT_NAME evtraj_opencv_io
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

# evtraj::image_io — PNG encoding, image and video reading, MJPG writing through that module.
# Links OpenCV's core only.
add_library(evtraj_image_io src/image_io.cc)
add_library(evtraj::image_io ALIAS evtraj_image_io)
target_include_directories(evtraj_image_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(evtraj_image_io PUBLIC cxx_std_20)
target_link_libraries(evtraj_image_io
  PUBLIC OpenCV::core evtraj::core
  PRIVATE ${CMAKE_DL_LIBS} evtraj_warnings)
target_compile_definitions(evtraj_image_io PRIVATE
  EVTRAJ_OPENCV_IO_MODULE_BUILD_PATH="$<TARGET_FILE:evtraj_opencv_io>")
add_dependencies(evtraj_image_io evtraj_opencv_io)

# evtraj::emulator — the emulation pipeline (trajectory -> frames -> events), the emulated
# dataset directory, previews and video/frames input. Used by `evtraj emulate` and the bench.
add_library(evtraj_emulator
  src/clock_jitter.cc
  src/emulate_directory.cc
  src/emulation.cc
  src/preview.cc
  src/threshold_spread.cc
  src/video_input.cc
)
add_library(evtraj::emulator ALIAS evtraj_emulator)
target_include_directories(evtraj_emulator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(evtraj_emulator PUBLIC cxx_std_20)
target_link_libraries(evtraj_emulator
  PUBLIC evtraj::pixel_model evtraj::render evtraj::scene evtraj::core
  PRIVATE evtraj::image_io OpenCV::imgproc OpenCV::core
          nlohmann_json::nlohmann_json Threads::Threads evtraj_warnings)

# code hashes (stage cache keys): the emulator (pixel model, analytic renderer, pipeline), and the
# OSMesa renderer apart, so that a change to it does not discard the studies that never render
# with it (stage_util.cc: TrackCode)
file(GLOB_RECURSE emulator_hashed CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/*.h
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.h ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
set(emulator_osmesa_hashed ${emulator_hashed})
list(FILTER emulator_hashed EXCLUDE REGEX "/osmesa_[^/]*$")
list(FILTER emulator_osmesa_hashed INCLUDE REGEX "/osmesa_[^/]*$")
evtraj_code_hash(emulator ${emulator_hashed})
evtraj_code_hash(emulator_osmesa ${emulator_osmesa_hashed})
