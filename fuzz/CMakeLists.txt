# libFuzzer harnesses (clang): cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DTETVR_FUZZ=ON
foreach(target vtk vtu off pvtu pvd camera tf npy plot3d)
  add_executable(fuzz_${target} fuzz_target.cpp)
  target_compile_definitions(fuzz_${target} PRIVATE TETVR_FUZZ_TARGET="${target}")
  target_link_libraries(fuzz_${target} PRIVATE tetvr)
  target_include_directories(fuzz_${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
