file(GLOB TETVR_SOURCES CONFIGURE_DEPENDS
  io/*.cpp mesh/*.cpp transfer/*.cpp view/*.cpp partition/*.cpp render/*.cpp
  comm/*.cpp image/*.cpp stats/*.cpp)
add_library(tetvr STATIC ${TETVR_SOURCES})
target_include_directories(tetvr
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr
  PUBLIC MPI::MPI_CXX nlohmann_json::nlohmann_json
  PRIVATE PNG::PNG ZLIB::ZLIB pugixml::pugixml $<BUILD_INTERFACE:tetvr_warnings> $<BUILD_INTERFACE:tetvr_fp>)
set_target_properties(tetvr PROPERTIES POSITION_INDEPENDENT_CODE ON)
