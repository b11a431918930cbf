find_package(GTest REQUIRED)
include(GoogleTest)
# The real datasets kept in the repository (data/), and the meshes derived
# from their raw originals at build time with the project's own converter
# (scripts/plot3d_to_vtk.py).
set(TETVR_DATA_DIR ${PROJECT_SOURCE_DIR}/data)
set(TETVR_DERIVED_DIR ${PROJECT_BINARY_DIR}/data)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(TETVR_PLOT3D ${PROJECT_SOURCE_DIR}/scripts/plot3d_to_vtk.py)
add_custom_command(
  OUTPUT ${TETVR_DERIVED_DIR}/oxygen_post_tet/post_tet.vtk
  COMMAND ${CMAKE_COMMAND} -E make_directory ${TETVR_DERIVED_DIR}/oxygen_post_tet
  COMMAND Python3::Interpreter ${TETVR_PLOT3D} ${TETVR_DATA_DIR}/oxygen_post_tet/postxyz.bin
          ${TETVR_DATA_DIR}/oxygen_post_tet/postq.bin ${TETVR_DERIVED_DIR}/oxygen_post_tet/post_tet.vtk
          --iblank --fields pressure,velocity_magnitude,stagnation_energy,iblank
  DEPENDS ${TETVR_PLOT3D} ${TETVR_DATA_DIR}/oxygen_post_tet/postxyz.bin ${TETVR_DATA_DIR}/oxygen_post_tet/postq.bin
  COMMENT "Oxygen Post: PLOT3D to tetrahedra (data/oxygen_post_tet)" VERBATIM)
add_custom_command(
  OUTPUT ${TETVR_DERIVED_DIR}/bluntfin_tet/bluntfin_tet.vtk ${TETVR_DERIVED_DIR}/bluntfin_tet/bluntfin_tet.off
  COMMAND ${CMAKE_COMMAND} -E make_directory ${TETVR_DERIVED_DIR}/bluntfin_tet
  COMMAND Python3::Interpreter ${TETVR_PLOT3D} ${PROJECT_SOURCE_DIR}/share/data/bluntfin/bluntfinxyz.bin
          ${PROJECT_SOURCE_DIR}/share/data/bluntfin/bluntfinq.bin ${TETVR_DERIVED_DIR}/bluntfin_tet/bluntfin_tet.vtk
          --off ${TETVR_DERIVED_DIR}/bluntfin_tet/bluntfin_tet.off --off-field density
  DEPENDS ${TETVR_PLOT3D} ${PROJECT_SOURCE_DIR}/share/data/bluntfin/bluntfinxyz.bin
          ${PROJECT_SOURCE_DIR}/share/data/bluntfin/bluntfinq.bin
  COMMENT "Blunt Fin: PLOT3D to tetrahedra (.vtk and .off)" VERBATIM)
add_custom_target(tetvr_derived_data ALL DEPENDS ${TETVR_DERIVED_DIR}/oxygen_post_tet/post_tet.vtk
                                                 ${TETVR_DERIVED_DIR}/bluntfin_tet/bluntfin_tet.vtk)
set(TEST_DEFS TETVR_DATA="${TETVR_DATA_DIR}"
              TETVR_DERIVED_DATA="${TETVR_DERIVED_DIR}"
              TETVR_TEST_OUTPUT="${CMAKE_CURRENT_BINARY_DIR}/output"
              TETVR_CLI="$<TARGET_FILE:tetvr_cli>"
              TETVR_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
              TETVR_SHARE="${PROJECT_SOURCE_DIR}/share")

# The independent float64 reference integrator, for the tests only.
add_library(tetvr_reference STATIC reference/reference_integrator.cpp reference/cell_reference.cpp)
target_include_directories(tetvr_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr_reference PUBLIC tetvr tetvr_fp)

file(GLOB UNIT_SOURCES CONFIGURE_DEPENDS unit/*.cpp)
add_executable(tetvr_unit_tests ${UNIT_SOURCES})
target_include_directories(tetvr_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR})
target_link_libraries(tetvr_unit_tests PRIVATE tetvr tetvr_reference GTest::gtest_main tetvr_warnings)
target_compile_definitions(tetvr_unit_tests PRIVATE ${TEST_DEFS})
gtest_discover_tests(tetvr_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

file(GLOB REGRESSION_SOURCES CONFIGURE_DEPENDS regression/*.cpp)
add_executable(tetvr_regression_tests ${REGRESSION_SOURCES})
target_include_directories(tetvr_regression_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr_regression_tests PRIVATE tetvr tetvr_reference GTest::gtest_main tetvr_warnings)
target_compile_definitions(tetvr_regression_tests PRIVATE ${TEST_DEFS})
add_dependencies(tetvr_regression_tests tetvr_cli)
add_dependencies(tetvr_unit_tests tetvr_derived_data)
gtest_discover_tests(tetvr_regression_tests PROPERTIES LABELS regression DISCOVERY_TIMEOUT 60)
# docs/cli.md and every subcommand's --help name the same options.
add_test(NAME cli.docs_match_help COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-cli-docs.sh $<TARGET_FILE:tetvr_cli>
                                          ${PROJECT_SOURCE_DIR}/docs/cli.md)
set_tests_properties(cli.docs_match_help PROPERTIES LABELS regression PASS_REGULAR_EXPRESSION "check-cli-docs: passed")
# The repository stands alone: nothing names a path outside it (only bench/ may, with a fallback).
add_test(NAME standalone.no_outside_paths COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-standalone.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(standalone.no_outside_paths PROPERTIES LABELS regression PASS_REGULAR_EXPRESSION "check-standalone: passed")
# One binary for every x86-64 CPU: no AVX instruction outside the AVX span kernels.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND NOT TETVR_NATIVE)
  add_test(NAME isa.no_avx_outside_the_kernels COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-isa.sh $<TARGET_FILE:tetvr_cli>)
  set_tests_properties(isa.no_avx_outside_the_kernels PROPERTIES LABELS regression PASS_REGULAR_EXPRESSION "check-isa: passed")
endif()

# The installed package on its own: a moved temporary prefix, run from
# another folder with neither tree in the environment (render, simulate,
# plot, the find_package example).
add_test(NAME install.prefix COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-install.sh ${PROJECT_BINARY_DIR})
set_tests_properties(install.prefix PROPERTIES LABELS install TIMEOUT 300 PASS_REGULAR_EXPRESSION "check-install: passed")

# The rest needs MPI (TETVR_MPI).
if(NOT TETVR_WITH_MPI)
  message(STATUS "tetvr: built without MPI: the mpi.* tests are left out")
  return()
endif()

# Tests at several rank counts, oversubscribed on a small machine.
add_executable(tetvr_mpi_check mpi/mpi_image_check.cpp mpi/mpi_gtest_main.cpp)
target_include_directories(tetvr_mpi_check PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(tetvr_mpi_check PRIVATE tetvr tetvr_mpi tetvr_reference tetvr_warnings GTest::gtest)
target_include_directories(tetvr_mpi_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(tetvr_mpi_check PRIVATE ${TEST_DEFS})
# MPI's own blocking calls yield when waiting even when not oversubscribed
# (np <= cores, where Open MPI otherwise spins), as tetvr's waits do: on a
# shared 2-core machine a spinning rank takes the core from the others.
set(TETVR_MPI_ENV OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
                  OMPI_MCA_mpi_yield_when_idle=1)
# Label "long" (make test-long, run by CI after make test): the rank counts
# whose cases the others already cover on a 2-core machine (4: an even count
# between 2 and 8, also run by mpi.stress.np4; 7: an odd one like 3 and 5)
# and the second stress run; each takes 1-2 minutes oversubscribed.
foreach(np 1 2 3 4 5 7 8)
  add_test(NAME mpi.images.np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_mpi_check>
                   --gtest_filter=Settings/*)
  set(labels mpi)
  if(np EQUAL 4 OR np EQUAL 7)
    set(labels "mpi;long")
  endif()
  set_tests_properties(mpi.images.np${np} PROPERTIES LABELS "${labels}" TIMEOUT 300 ENVIRONMENT "${TETVR_MPI_ENV}"
                       PROCESSORS 2)
endforeach()
foreach(np 4 8)
  add_test(NAME mpi.stress.np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_mpi_check> --gtest_filter=Stress/*)
  set(labels mpi)
  if(np EQUAL 8)
    set(labels "mpi;long")
  endif()
  set_tests_properties(mpi.stress.np${np} PROPERTIES LABELS "${labels}" TIMEOUT 300 ENVIRONMENT "${TETVR_MPI_ENV}"
                       PROCESSORS 2)
endforeach()
# Threads per rank under MPI (MPI_THREAD_MULTIPLE), the model predicting each thread.
foreach(cfg "1;3" "2;2" "3;2")
  list(GET cfg 0 np)
  list(GET cfg 1 threads)
  add_test(NAME mpi.images.np${np}.threads${threads}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_mpi_check>
                   --gtest_filter=Settings/* --threads ${threads})
  set_tests_properties(mpi.images.np${np}.threads${threads} PROPERTIES LABELS mpi TIMEOUT 300
                       ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2)
endforeach()
# Bad settings: a clear error on rank 0 and a clean exit of every rank.
foreach(bad "--buffer-depth;0;buffer-depth" "--regions;0;regions" "--interleave;diagonal;interleave" "--poll-interval;0;poll-interval" "--sync-interval;-1;sync-interval")
  list(GET bad 0 opt)
  list(GET bad 1 val)
  list(GET bad 2 name)
  add_test(NAME mpi.bad_setting.${name}.np3
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_cli> render
                   ${TETVR_DATA_DIR}/vtk_post_small/post.vtk ${opt} ${val} --out "")
  set_tests_properties(mpi.bad_setting.${name}.np3 PROPERTIES LABELS mpi TIMEOUT 60 ENVIRONMENT "${TETVR_MPI_ENV}"
                       PASS_REGULAR_EXPRESSION "tetvr: error: --${name}")
endforeach()
add_test(NAME mpi.bad_file.np3
         COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_cli> render
                 ${CMAKE_CURRENT_BINARY_DIR}/no-such-mesh.vtk --out "")
set_tests_properties(mpi.bad_file.np3 PROPERTIES LABELS mpi TIMEOUT 60 ENVIRONMENT "${TETVR_MPI_ENV}"
                     PASS_REGULAR_EXPRESSION "no-such-mesh.vtk: cannot open")

# A rank failing in a test's setup (an exception: a missing file; or an
# ASSERT) ends every rank within seconds with its message, never a hang.
add_executable(tetvr_mpi_failing_rank_check mpi/mpi_failing_rank_check.cpp mpi/mpi_gtest_main.cpp)
target_include_directories(tetvr_mpi_failing_rank_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr_mpi_failing_rank_check PRIVATE tetvr tetvr_mpi tetvr_warnings GTest::gtest)
foreach(cfg "ThrowsInSetup;rank 1: FailingRank.ThrowsInSetup: .*no-such-mesh.vtk: cannot open"
            "FatalFailureInSetup;rank 1: FailingRank.FatalFailureInSetup: .*mpi_failing_rank_check.cpp:[0-9]+: a fatal failure")
  list(GET cfg 0 name)
  list(GET cfg 1 want)
  add_test(NAME mpi.failing_rank.${name}.np3
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/expect_failure.sh "${want}"
                   ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 ${MPIEXEC_PREFLAGS}
                   $<TARGET_FILE:tetvr_mpi_failing_rank_check> --gtest_filter=FailingRank.${name})
  set_tests_properties(mpi.failing_rank.${name}.np3 PROPERTIES LABELS mpi TIMEOUT 60 ENVIRONMENT "${TETVR_MPI_ENV}"
                       PASS_REGULAR_EXPRESSION "expect_failure: passed")
endforeach()

# Two renderers at once on disjoint sub-communicators, each rank with its own slab.
add_executable(tetvr_mpi_subcomm_check mpi/mpi_subcomm_check.cpp mpi/mpi_gtest_main.cpp)
target_include_directories(tetvr_mpi_subcomm_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr_mpi_subcomm_check PRIVATE tetvr tetvr_mpi tetvr_reference tetvr_warnings GTest::gtest)
target_compile_definitions(tetvr_mpi_subcomm_check PRIVATE ${TEST_DEFS})
foreach(np 2 4 5)
  add_test(NAME mpi.subcomm.np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_mpi_subcomm_check>)
  set_tests_properties(mpi.subcomm.np${np} PROPERTIES LABELS mpi TIMEOUT 120 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2)
endforeach()
# Surfaces and depth (issue 24): each rank its share of the layer and fragments.
add_executable(tetvr_mpi_depth_check mpi/mpi_depth_check.cpp mpi/mpi_gtest_main.cpp)
target_include_directories(tetvr_mpi_depth_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr_mpi_depth_check PRIVATE tetvr tetvr_mpi tetvr_reference tetvr_warnings GTest::gtest)
target_compile_definitions(tetvr_mpi_depth_check PRIVATE ${TEST_DEFS})
foreach(np 2 3 4)
  add_test(NAME mpi.depth.np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_mpi_depth_check>)
  set_tests_properties(mpi.depth.np${np} PROPERTIES LABELS mpi TIMEOUT 120 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2)
endforeach()
# Parallel reading (.pvtu), series (.pvd) and field lists through the CLI.
add_test(NAME mpi.pvtu_series
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/pvtu_check.sh $<TARGET_FILE:tetvr_cli> ${MPIEXEC_EXECUTABLE}
                 ${TETVR_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/output/pvtu)
set_tests_properties(mpi.pvtu_series PROPERTIES LABELS mpi TIMEOUT 300 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2
                     PASS_REGULAR_EXPRESSION "pvtu_check: all passed")
# Failures end the job: a write error on rank 0 in the middle of a
# multi-frame render ends every rank (exit 4); a rank killed mid-frame ends
# the job within 10 s.
add_test(NAME mpi.write_error.np3
         COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_cli> render
                 ${TETVR_DATA_DIR}/vtk_post_small/post.vtk --view +x,iso,+y --size 32x32 --no-table
                 --out ${CMAKE_CURRENT_BINARY_DIR}/output/no_such_folder/frame.png)
set_tests_properties(mpi.write_error.np3 PROPERTIES LABELS mpi TIMEOUT 60 ENVIRONMENT "${TETVR_MPI_ENV}"
                     PASS_REGULAR_EXPRESSION "frame_000.png: cannot write PNG")
# One rank failing at each stage (read, distribute, a frame while the others
# are in it, the gather while the others are in it): one message naming the
# rank, every rank ends, exit 2. (The write stage: mpi.write_error above.)
foreach(stage read:1 distribute:2 frame:1 frame:0 gather:2 gather:0)
  string(REPLACE ":" "_rank" name ${stage})
  string(REGEX REPLACE ":.*" "" s ${stage})
  string(REGEX REPLACE ".*:" "" r ${stage})
  add_test(NAME mpi.fail_at.${name}.np3
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/expect_failure.sh
                   "tetvr: error: injected failure at ${s} \\(TETVR_FAIL_AT\\) \\(rank ${r}\\)"
                   ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_cli> render
                   ${TETVR_DATA_DIR}/vtk_post_small/post.vtk --view +x,iso,+y --size 32x32 --no-table --out "")
  set_tests_properties(mpi.fail_at.${name}.np3 PROPERTIES LABELS mpi TIMEOUT 60
                       ENVIRONMENT "${TETVR_MPI_ENV};TETVR_FAIL_AT=${stage}"
                       PASS_REGULAR_EXPRESSION "expect_failure: passed")
endforeach()
add_test(NAME mpi.killed_rank
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/killed_rank.sh $<TARGET_FILE:tetvr_cli> ${MPIEXEC_EXECUTABLE}
                 ${TETVR_DATA_DIR}/vtk_post_small/post.vtk)
set_tests_properties(mpi.killed_rank PROPERTIES LABELS mpi TIMEOUT 60 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2
                     RUN_SERIAL TRUE PASS_REGULAR_EXPRESSION "killed_rank: passed")
# Surfaces under mpiexec: each rank's boundary and isosurface of its pieces give the single-rank image.
add_test(NAME mpi.surfaces
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/surface_check.sh $<TARGET_FILE:tetvr_cli> ${MPIEXEC_EXECUTABLE}
                 ${TETVR_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/output/surfaces)
set_tests_properties(mpi.surfaces PROPERTIES LABELS mpi TIMEOUT 300 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2
                     PASS_REGULAR_EXPRESSION "surface_check: all passed")
# Threads under mpiexec: the same image bit for bit for any thread count.
add_test(NAME mpi.threads
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/threads_check.sh $<TARGET_FILE:tetvr_cli> ${MPIEXEC_EXECUTABLE}
                 ${TETVR_DATA_DIR} ${CMAKE_CURRENT_BINARY_DIR}/output/threads)
set_tests_properties(mpi.threads PROPERTIES LABELS mpi TIMEOUT 300 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2
                     PASS_REGULAR_EXPRESSION "threads_check: all passed")
# Broken pieces: one clear error naming the file, every rank exits, no hang.
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/output)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/output/missing_piece.pvtu
  "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid><PPointData/>\n"
  "<Piece Source=\"pvtu/post_slabs_0.vtu\"/><Piece Source=\"pvtu/no_such_piece.vtu\"/><Piece Source=\"pvtu/post_slabs_2.vtu\"/>\n"
  "</PUnstructuredGrid></VTKFile>\n")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/output/undeclared_array.pvtu
  "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\"><PUnstructuredGrid><PPointData><PDataArray Name=\"Velocity\"/></PPointData>\n"
  "<Piece Source=\"pvtu/post_slabs_0.vtu\"/><Piece Source=\"pvtu/post_slabs_1.vtu\"/>\n"
  "</PUnstructuredGrid></VTKFile>\n")
foreach(bad "missing_piece;no_such_piece.vtu: cannot open" "undeclared_array;lacks point array 'Velocity'")
  list(GET bad 0 name)
  list(GET bad 1 want)
  add_test(NAME mpi.bad_pvtu.${name}.np3
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_cli> render
                   ${CMAKE_CURRENT_BINARY_DIR}/output/${name}.pvtu --out "")
  set_tests_properties(mpi.bad_pvtu.${name}.np3 PROPERTIES LABELS mpi TIMEOUT 60 ENVIRONMENT "${TETVR_MPI_ENV}"
                       PASS_REGULAR_EXPRESSION "${want}" DEPENDS mpi.pvtu_series)
endforeach()

# ---- harden (issue 26): entries kept in this block to ease merging ---------
# Errors every rank meets together are printed once, by rank 0 (pieces that
# disagree across ranks, a series step with another mesh, too many frames).
add_test(NAME mpi.errors_once.np3
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/errors_once.sh $<TARGET_FILE:tetvr_cli> ${MPIEXEC_EXECUTABLE}
                 ${CMAKE_CURRENT_BINARY_DIR}/output)
set_tests_properties(mpi.errors_once.np3 PROPERTIES LABELS mpi TIMEOUT 300 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2
                     PASS_REGULAR_EXPRESSION "errors_once: all passed")
# ---- end harden -------------------------------------------------------------

# ---- coopread (issue 23 item 3): one .vtu read by every rank --------------
add_executable(tetvr_coop_vtu_writer mpi/coop_vtu_writer.cpp)
target_link_libraries(tetvr_coop_vtu_writer PRIVATE tetvr tetvr_warnings)
add_test(NAME mpi.coop_read
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/coop_read_check.sh $<TARGET_FILE:tetvr_cli>
                 $<TARGET_FILE:tetvr_coop_vtu_writer> ${MPIEXEC_EXECUTABLE} ${TETVR_DATA_DIR} ${PROJECT_SOURCE_DIR}/share
                 ${CMAKE_CURRENT_BINARY_DIR}/output/coop_read)
set_tests_properties(mpi.coop_read PROPERTIES LABELS mpi TIMEOUT 300 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2
                     PASS_REGULAR_EXPRESSION "coop_read_check: all passed")
