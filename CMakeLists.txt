cmake_minimum_required(VERSION 3.21)
project(tetvr VERSION 0.1.0 LANGUAGES CXX)

option(TETVR_BUILD_TESTS "Build the tests" ON)
option(TETVR_SANITIZE "Build with AddressSanitizer + UBSan" OFF)
option(TETVR_TSAN "Build with ThreadSanitizer" OFF)
option(TETVR_FUZZ "Build the libFuzzer harnesses (clang; ASan + UBSan on everything)" OFF)
# One binary for every CPU of the architecture: the library is built for its
# baseline (x86-64: SSE2) and the span kernels once per instruction set
# (SSE2, AVX2, AVX-512F), chosen at run time (src/render/span_dispatch.cpp).
# ON builds everything for this machine's CPU instead (-march=native, one
# span kernel: it will not run on older CPUs).
option(TETVR_NATIVE "Build for this machine's CPU only (-march=native)" OFF)
# MPI is optional: without it the core library, the CLI (one process, its
# threads) and the Python module build and run; tetvr::mpi (the transport
# over a caller's communicator), the CLI under mpiexec and mpi4py support
# come with it. ON uses MPI when it is found, and says so when it is not.
option(TETVR_MPI "Build tetvr::mpi and the CLI's mpiexec support (when MPI is found)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(TetvrWarnings)
include(TetvrSanitizers)
if(TETVR_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native TETVR_HAVE_MARCH_NATIVE)
  if(TETVR_HAVE_MARCH_NATIVE)
    add_compile_options(-march=native)
    # Not AVX-512: the lanes are 256 bits wide, and valgrind (callgrind,
    # memcheck) cannot run AVX-512 code.
    check_cxx_compiler_flag(-mno-avx512f TETVR_HAVE_NO_AVX512)
    if(TETVR_HAVE_NO_AVX512)
      add_compile_options(-mno-avx512f)
    endif()
  endif()
endif()

include(GNUInstallDirs)
set(TETVR_SHARE_DIR ${CMAKE_INSTALL_DATADIR}/tetvr)
set(TETVR_WITH_MPI OFF)
if(TETVR_MPI)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(TETVR_WITH_MPI ON)
  else()
    message(WARNING "tetvr: MPI (C++) not found: building without it, as with -DTETVR_MPI=OFF (the library and "
                    "the CLI run one process with threads; no tetvr::mpi, no mpiexec). Install Open MPI "
                    "(libopenmpi-dev) and reconfigure for parallel rendering.")
  endif()
else()
  message(STATUS "tetvr: TETVR_MPI=OFF: one process with threads; no tetvr::mpi, no mpiexec")
endif()
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3.9 REQUIRED)
if(NOT SKBUILD)
  find_package(CLI11 REQUIRED)
endif()
find_package(pugixml REQUIRED)

add_subdirectory(src)
if(TETVR_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()
# `pip install .` (scikit-build-core sets SKBUILD): the library and the Python
# extension only; the wheel holds the package, not the C++ install.
if(SKBUILD)
  add_subdirectory(python)
  return()
endif()
add_subdirectory(apps/tetvr)
if(TETVR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
add_subdirectory(bench)

include(TetvrInstall)
