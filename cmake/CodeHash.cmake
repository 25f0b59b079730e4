# Code hashes for the stage cache: a stage's key holds the hash of the sources of every module it
# runs, so a cached result never outlives the code that made it (no hand-bumped versions).
#
# evtraj_code_hash(<name> <path>...): module <name> is the given files and every .h/.cc file under
# the given folders.
# evtraj_code_hash_generate(<out.cc>): at build time, writes <out.cc> defining the table read by
# evtraj/study/code_hash.h; it is regenerated whenever one of the files changes (the hash covers
# each file's path relative to the source tree and its bytes). The table also holds a
# "toolchain" entry: compiler, build type, flags and instruction set, which change the floating-
# point roundings of the same sources (an -O2 sanitizer build trains to other last digits than
# the -O3 release one), so a result never outlives the build that made it either.

function(evtraj_code_hash name)
  set(files)
  foreach(path ${ARGN})
    if(IS_DIRECTORY ${path})
      file(GLOB_RECURSE found CONFIGURE_DEPENDS ${path}/*.h ${path}/*.cc)
      list(APPEND files ${found})
    else()
      list(APPEND files ${path})
    endif()
  endforeach()
  list(SORT files)
  set_property(GLOBAL APPEND PROPERTY EVTRAJ_CODE_HASH_NAMES ${name})
  set_property(GLOBAL PROPERTY EVTRAJ_CODE_HASH_FILES_${name} ${files})
endfunction()

function(evtraj_code_hash_generate out)
  get_property(names GLOBAL PROPERTY EVTRAJ_CODE_HASH_NAMES)
  set(list_file ${CMAKE_CURRENT_BINARY_DIR}/code_hash_inputs.cmake)
  string(TOUPPER "${CMAKE_BUILD_TYPE}" type)
  get_directory_property(options DIRECTORY ${PROJECT_SOURCE_DIR} COMPILE_OPTIONS)
  set(toolchain "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, ${CMAKE_BUILD_TYPE}:")
  string(APPEND toolchain " ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${type}} ${options}")
  string(APPEND toolchain ", Eigen ${Eigen3_VERSION}")
  if(EVTRAJ_NATIVE)
    cmake_host_system_information(RESULT cpu QUERY PROCESSOR_DESCRIPTION)
    string(APPEND toolchain ", native on ${cpu}")
  endif()
  string(REGEX REPLACE "  +" " " toolchain "${toolchain}")
  string(REPLACE "\"" "'" toolchain "${toolchain}")
  set(content "set(EVTRAJ_CODE_HASH_NAMES ${names})\nset(EVTRAJ_TOOLCHAIN \"${toolchain}\")\n")
  set(all)
  foreach(name ${names})
    get_property(files GLOBAL PROPERTY EVTRAJ_CODE_HASH_FILES_${name})
    string(APPEND content "set(EVTRAJ_CODE_HASH_FILES_${name} \"${files}\")\n")
    list(APPEND all ${files})
  endforeach()
  file(WRITE ${list_file}.new "${content}")
  file(COPY_FILE ${list_file}.new ${list_file} ONLY_IF_DIFFERENT)
  list(REMOVE_DUPLICATES all)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DINPUTS=${list_file} -DOUT=${out} -DROOT=${PROJECT_SOURCE_DIR}
            -P ${PROJECT_SOURCE_DIR}/cmake/code_hash_write.cmake
    DEPENDS ${all} ${list_file} ${PROJECT_SOURCE_DIR}/cmake/code_hash_write.cmake
    COMMENT "Hashing module sources for the stage cache"
    VERBATIM)
endfunction()
