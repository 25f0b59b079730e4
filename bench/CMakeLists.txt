# The evtraj command-line program: one subcommand per stage. Only bench/ knows every stage.
add_executable(evtraj
  app/main.cc
  app/cmd_simulate.cc
)
target_include_directories(evtraj PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(evtraj PRIVATE evtraj::core CLI11::CLI11 evtraj_warnings)
target_link_libraries(evtraj PRIVATE evtraj::sim)
target_compile_definitions(evtraj PRIVATE EVTRAJ_VERSION="${PROJECT_VERSION}"
  EVTRAJ_DEFAULT_SHARED_DIR="${EVTRAJ_SHARED_DIR}")

if(EVTRAJ_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()
