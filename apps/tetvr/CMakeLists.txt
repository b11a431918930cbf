# The CLI is built against the public headers (include/) alone. Without MPI
# (TETVR_MPI) it is one process with threads; under mpiexec it says so.
file(GLOB CLI_SOURCES CONFIGURE_DEPENDS *.cpp)
add_executable(tetvr_cli ${CLI_SOURCES})
set_target_properties(tetvr_cli PROPERTIES OUTPUT_NAME tetvr RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(tetvr_cli PRIVATE tetvr CLI11::CLI11 tetvr_warnings tetvr_fp)
if(TETVR_WITH_MPI)
  target_link_libraries(tetvr_cli PRIVATE tetvr_mpi)
  target_compile_definitions(tetvr_cli PRIVATE TETVR_CLI_MPI=1)
endif()
# Where `tetvr plot` finds share/tetvr/plot_stats.py: from the build folder,
# the source tree's share/; installed, the prefix's share/tetvr, found from
# the executable's own folder (so the prefix may move).
file(RELATIVE_PATH TETVR_SHARE_FROM_BIN ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/tetvr)
target_compile_definitions(tetvr_cli PRIVATE TETVR_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           TETVR_BUILD_DIR="${PROJECT_BINARY_DIR}" TETVR_SHARE_FROM_BIN="${TETVR_SHARE_FROM_BIN}")
