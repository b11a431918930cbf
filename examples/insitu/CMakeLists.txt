# A mock simulation rendering in situ, built against an installed tetvr:
#   cmake -S examples/insitu -B build-example -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.21)
project(tetvr_insitu_example LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(tetvr REQUIRED)
find_package(MPI REQUIRED COMPONENTS CXX)
add_executable(insitu insitu.cpp)
target_link_libraries(insitu PRIVATE tetvr::tetvr tetvr::mpi)
