# tetvr: the core library has no MPI in it (the renderer talks to a
# Transport); tetvr_mpi adds the transport over a caller's MPI communicator
# (tetvr/mpi.hpp), as IceT's core and MPI libraries.
file(GLOB TETVR_SOURCES CONFIGURE_DEPENDS
  io/*.cpp mesh/*.cpp transfer/*.cpp view/*.cpp partition/*.cpp render/*.cpp
  comm/*.cpp image/*.cpp stats/*.cpp)
list(REMOVE_ITEM TETVR_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/comm/mpi_transport.cpp)
add_library(tetvr STATIC ${TETVR_SOURCES})
target_include_directories(tetvr
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
find_package(Threads REQUIRED)
target_link_libraries(tetvr
  PUBLIC nlohmann_json::nlohmann_json
  PRIVATE PNG::PNG ZLIB::ZLIB pugixml::pugixml Threads::Threads
          $<BUILD_INTERFACE:tetvr_warnings> $<BUILD_INTERFACE:tetvr_fp>)
set_target_properties(tetvr PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME tetvr)
add_library(tetvr::tetvr ALIAS tetvr)

add_library(tetvr_mpi STATIC comm/mpi_transport.cpp)
target_include_directories(tetvr_mpi PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr_mpi PUBLIC tetvr MPI::MPI_CXX PRIVATE $<BUILD_INTERFACE:tetvr_warnings>)
set_target_properties(tetvr_mpi PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME mpi)
add_library(tetvr::mpi ALIAS tetvr_mpi)
