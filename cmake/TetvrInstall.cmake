# cmake --install: the CLI, the static libraries, the public headers, the
# CMake package (find_package(tetvr)), share/tetvr (the plotting script the
# CLI's `plot` runs, the transfer functions and cameras of the demo) and the
# documentation with the find_package example, all under GNUInstallDirs.
# The installed CLI finds share/tetvr relative to its own executable
# (apps/tetvr/cmd_plot.cpp), so the prefix can be moved.
include(CMakePackageConfigHelpers)
set(TETVR_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/tetvr)
set(TETVR_INSTALL_TARGETS tetvr tetvr_cli)
if(TETVR_WITH_MPI)
  list(APPEND TETVR_INSTALL_TARGETS tetvr_mpi)
endif()
install(TARGETS ${TETVR_INSTALL_TARGETS} EXPORT tetvrTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(TETVR_WITH_MPI)
  install(DIRECTORY include/tetvr DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
else()  # tetvr/mpi.hpp needs <mpi.h> and the library it declares is not built
  install(DIRECTORY include/tetvr DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} PATTERN mpi.hpp EXCLUDE)
endif()
install(EXPORT tetvrTargets NAMESPACE tetvr:: DESTINATION ${TETVR_CMAKE_DIR})
configure_package_config_file(cmake/tetvrConfig.cmake.in ${PROJECT_BINARY_DIR}/tetvrConfig.cmake
                              INSTALL_DESTINATION ${TETVR_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/tetvrConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/tetvrConfig.cmake ${PROJECT_BINARY_DIR}/tetvrConfigVersion.cmake
        DESTINATION ${TETVR_CMAKE_DIR})
# share/tetvr: what `tetvr plot` runs and the demo's transfer functions and cameras.
install(PROGRAMS share/plot_stats.py DESTINATION ${TETVR_SHARE_DIR})
file(GLOB TETVR_SHARE_JSON ${PROJECT_SOURCE_DIR}/share/*.json)
install(FILES ${TETVR_SHARE_JSON} DESTINATION ${TETVR_SHARE_DIR})
# share/doc/tetvr: the README, docs/ (with its figures) and the find_package example.
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY examples/insitu DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
