# Example predictors for the open benchmark (docs/open_benchmark.md). The Python one needs only
# NumPy; the C++ one links the evtraj core library.
add_executable(evtraj_example_const_accel cpp_const_accel/const_accel.cc)
target_link_libraries(evtraj_example_const_accel PRIVATE evtraj::core evtraj_warnings)
