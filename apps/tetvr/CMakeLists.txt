# The CLI is built against the public headers (include/) alone.
file(GLOB CLI_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(tetvr_cli ${CLI_SOURCES})
set_target_properties(tetvr_cli PROPERTIES OUTPUT_NAME tetvr RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(tetvr_cli PRIVATE tetvr tetvr_mpi CLI11::CLI11 tetvr_warnings tetvr_fp)
target_compile_definitions(tetvr_cli PRIVATE TETVR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
