# Debian's narrow OpenCV packages (libopencv-{core,imgproc,imgcodecs,videoio}-dev) ship headers and
# libraries but no OpenCVConfig.cmake (that comes with libopencv-dev, which pulls in GUI toolkits).
# This finds them directly and defines imported targets OpenCV::<component>.
find_path(OpenCVNarrow_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(component core imgproc imgcodecs videoio)
  find_library(OpenCVNarrow_${component}_LIBRARY opencv_${component} REQUIRED)
  if(NOT TARGET OpenCV::${component})
    add_library(OpenCV::${component} UNKNOWN IMPORTED)
    set_target_properties(OpenCV::${component} PROPERTIES
      IMPORTED_LOCATION "${OpenCVNarrow_${component}_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${OpenCVNarrow_INCLUDE_DIR}")
  endif()
endforeach()
set(OpenCVNarrow_FOUND TRUE)
