# libFuzzer targets, one per event-file reader; scripts/fuzz.sh configures build-fuzz with clang,
# ASan/UBSan and coverage instrumentation, builds these and runs each for a bounded time.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(STATUS "EVTRAJ_BUILD_FUZZERS needs clang (found ${CMAKE_CXX_COMPILER_ID}): skipped")
  return()
endif()

# EventFormat values: kDat 0, kEvt2 1, kEvt3 2, kText 3.
set(EVTRAJ_FUZZ_READERS dat=0 evt2=1 evt3=2 text=3)
foreach(entry ${EVTRAJ_FUZZ_READERS})
  string(REPLACE "=" ";" pair "${entry}")
  list(GET pair 0 reader)
  list(GET pair 1 value)
  add_executable(fuzz_${reader} event_file_fuzzer.cc)
  target_compile_definitions(fuzz_${reader} PRIVATE EVTRAJ_FUZZ_FORMAT=${value})
  target_link_libraries(fuzz_${reader} PRIVATE evtraj::core evtraj_warnings)
  target_compile_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
endforeach()
