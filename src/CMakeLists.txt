# tetvr: the core library has no MPI in it (the renderer talks to a
# Transport); tetvr_mpi adds the transport over a caller's MPI communicator
# (tetvr/mpi.hpp), as IceT's core and MPI libraries.
file(GLOB TETVR_SOURCES CONFIGURE_DEPENDS
  io/*.cpp mesh/*.cpp transfer/*.cpp view/*.cpp partition/*.cpp render/*.cpp
  comm/*.cpp image/*.cpp stats/*.cpp surface/*.cpp)
list(REMOVE_ITEM TETVR_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/comm/mpi_transport.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/render/span_kernel.cpp)

# The span kernels (render/span_kernel.cpp), built once per instruction set,
# each in its own namespace (TETVR_ISA_NS) with its own flags; the renderer
# picks one at run time (render/span_dispatch.cpp). The rest of the library
# is built for the baseline of the target (x86-64: SSE2), so one binary runs
# on any CPU of the architecture.
set(TETVR_SPAN_OBJECTS)
function(tetvr_span_kernel isa fn flags)
  add_library(tetvr_span_${isa} OBJECT render/span_kernel.cpp)
  target_include_directories(tetvr_span_${isa} PRIVATE ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(tetvr_span_${isa} PRIVATE nlohmann_json::nlohmann_json tetvr_warnings tetvr_fp)
  target_compile_definitions(tetvr_span_${isa} PRIVATE TETVR_ISA_NS=${isa} TETVR_SPAN_KERNEL=${fn} ${ARGN})
  target_compile_options(tetvr_span_${isa} PRIVATE ${flags})
  set_target_properties(tetvr_span_${isa} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  set(TETVR_SPAN_OBJECTS ${TETVR_SPAN_OBJECTS} $<TARGET_OBJECTS:tetvr_span_${isa}> PARENT_SCOPE)
endfunction()
tetvr_span_kernel(base spanKernelSse2 "" TETVR_SPAN_SCALAR=spanKernelScalar)
set(TETVR_SPAN_DEFS)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND NOT TETVR_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-mavx2 TETVR_HAVE_MAVX2)
  check_cxx_compiler_flag(-mavx512f TETVR_HAVE_MAVX512F)
  if(TETVR_HAVE_MAVX2)
    tetvr_span_kernel(avx2 spanKernelAvx2 "-mavx2")
    list(APPEND TETVR_SPAN_DEFS TETVR_HAVE_AVX2)
  endif()
  if(TETVR_HAVE_MAVX512F)
    tetvr_span_kernel(avx512 spanKernelAvx512 "-mavx512f")
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")  # (GCC 12 warns inside its own AVX-512 headers: _mm512_cvtpd_ps)
      target_compile_options(tetvr_span_avx512 PRIVATE -Wno-uninitialized -Wno-maybe-uninitialized)
    endif()
    list(APPEND TETVR_SPAN_DEFS TETVR_HAVE_AVX512)
  endif()
endif()
add_library(tetvr STATIC ${TETVR_SOURCES} ${TETVR_SPAN_OBJECTS})
target_compile_definitions(tetvr PRIVATE ${TETVR_SPAN_DEFS})
target_include_directories(tetvr
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(Threads REQUIRED)
# The .vtu reader's codecs: OpenSSL's base64 (EVP_DecodeBlock) and
# libdeflate for whole zlib blocks (about twice zlib's inflate speed).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# Surface files: .stl and .obj through Assimp (surface/surface_reader.cpp).
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
target_link_libraries(tetvr
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE PNG::PNG ZLIB::ZLIB pugixml::pugixml Threads::Threads OpenSSL::Crypto PkgConfig::LIBDEFLATE PkgConfig::ASSIMP
          $<BUILD_INTERFACE:tetvr_warnings> $<BUILD_INTERFACE:tetvr_fp>)
set_target_properties(tetvr PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME tetvr)
add_library(tetvr::tetvr ALIAS tetvr)

# With MPI only (TETVR_MPI, CMakeLists.txt).
if(TETVR_WITH_MPI)
  add_library(tetvr_mpi STATIC comm/mpi_transport.cpp)
  target_include_directories(tetvr_mpi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(tetvr_mpi PUBLIC tetvr MPI::MPI_CXX PRIVATE $<BUILD_INTERFACE:tetvr_warnings>)
  set_target_properties(tetvr_mpi PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME mpi)
  add_library(tetvr::mpi ALIAS tetvr_mpi)
endif()
