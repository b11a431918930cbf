find_package(GTest REQUIRED)
include(GoogleTest)
set(TEST_DEFS TETVR_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
              TETVR_TEST_OUTPUT="${CMAKE_CURRENT_BINARY_DIR}/output"
              TETVR_CLI="$<TARGET_FILE:tetvr_cli>"
              TETVR_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")

# The independent float64 reference integrator, for the tests only.
add_library(tetvr_reference STATIC reference/reference_integrator.cpp)
target_include_directories(tetvr_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr_reference PUBLIC tetvr tetvr_fp)

file(GLOB UNIT_SOURCES CONFIGURE_DEPENDS unit/*.cpp)
add_executable(tetvr_unit_tests ${UNIT_SOURCES})
target_include_directories(tetvr_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr_unit_tests PRIVATE tetvr tetvr_reference GTest::gtest_main tetvr_warnings)
target_compile_definitions(tetvr_unit_tests PRIVATE ${TEST_DEFS})
gtest_discover_tests(tetvr_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

file(GLOB REGRESSION_SOURCES CONFIGURE_DEPENDS regression/*.cpp)
add_executable(tetvr_regression_tests ${REGRESSION_SOURCES})
target_include_directories(tetvr_regression_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr_regression_tests PRIVATE tetvr tetvr_reference GTest::gtest_main tetvr_warnings)
target_compile_definitions(tetvr_regression_tests PRIVATE ${TEST_DEFS})
add_dependencies(tetvr_regression_tests tetvr_cli)
gtest_discover_tests(tetvr_regression_tests PROPERTIES LABELS regression DISCOVERY_TIMEOUT 60)
# docs/cli.md and every subcommand's --help name the same options.
add_test(NAME cli.docs_match_help COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-cli-docs.sh $<TARGET_FILE:tetvr_cli>
                                          ${PROJECT_SOURCE_DIR}/docs/cli.md)
set_tests_properties(cli.docs_match_help PROPERTIES LABELS regression PASS_REGULAR_EXPRESSION "check-cli-docs: passed")
# One binary for every x86-64 CPU: no AVX instruction outside the AVX span kernels.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64" AND NOT TETVR_NATIVE)
  add_test(NAME isa.no_avx_outside_the_kernels COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-isa.sh $<TARGET_FILE:tetvr_cli>)
  set_tests_properties(isa.no_avx_outside_the_kernels PROPERTIES LABELS regression PASS_REGULAR_EXPRESSION "check-isa: passed")
endif()

# Tests at several rank counts, oversubscribed on a small machine.
add_executable(tetvr_mpi_check mpi/mpi_image_check.cpp mpi/mpi_gtest_main.cpp)
target_include_directories(tetvr_mpi_check PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(tetvr_mpi_check PRIVATE tetvr tetvr_mpi tetvr_reference tetvr_warnings GTest::gtest)
target_include_directories(tetvr_mpi_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(tetvr_mpi_check PRIVATE ${TEST_DEFS})
set(TETVR_MPI_ENV OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1)
foreach(np 1 2 3 4 5 7 8)
  add_test(NAME mpi.images.np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_mpi_check>
                   --gtest_filter=Settings/*)
  set_tests_properties(mpi.images.np${np} PROPERTIES LABELS mpi TIMEOUT 300 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2)
endforeach()
foreach(np 4 8)
  add_test(NAME mpi.stress.np${np}
           COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_mpi_check> --gtest_filter=Stress/*)
  set_tests_properties(mpi.stress.np${np} PROPERTIES LABELS mpi TIMEOUT 300 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2)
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
                   ${PROJECT_SOURCE_DIR}/../shared/data/vtk_post_small/post.vtk ${opt} ${val} --out "")
  set_tests_properties(mpi.bad_setting.${name}.np3 PROPERTIES LABELS mpi TIMEOUT 60 ENVIRONMENT "${TETVR_MPI_ENV}"
                       PASS_REGULAR_EXPRESSION "tetvr: error: --${name}")
endforeach()
add_test(NAME mpi.bad_file.np3
         COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_cli> render
                 ${CMAKE_CURRENT_BINARY_DIR}/no-such-mesh.vtk --out "")
set_tests_properties(mpi.bad_file.np3 PROPERTIES LABELS mpi TIMEOUT 60 ENVIRONMENT "${TETVR_MPI_ENV}"
                     PASS_REGULAR_EXPRESSION "no-such-mesh.vtk: cannot open")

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
# Parallel reading (.pvtu), series (.pvd) and field lists through the CLI.
add_test(NAME mpi.pvtu_series
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/pvtu_check.sh $<TARGET_FILE:tetvr_cli> ${MPIEXEC_EXECUTABLE}
                 ${PROJECT_SOURCE_DIR}/../shared/data ${CMAKE_CURRENT_BINARY_DIR}/output/pvtu)
set_tests_properties(mpi.pvtu_series PROPERTIES LABELS mpi TIMEOUT 300 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2
                     PASS_REGULAR_EXPRESSION "pvtu_check: all passed")
# Failures end the job: a write error on rank 0 in the middle of a
# multi-frame render ends every rank (exit 4); a rank killed mid-frame ends
# the job within 10 s.
add_test(NAME mpi.write_error.np3
         COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 3 ${MPIEXEC_PREFLAGS} $<TARGET_FILE:tetvr_cli> render
                 ${PROJECT_SOURCE_DIR}/../shared/data/vtk_post_small/post.vtk --view +x,iso,+y --size 32x32 --no-table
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
                   ${PROJECT_SOURCE_DIR}/../shared/data/vtk_post_small/post.vtk --view +x,iso,+y --size 32x32 --no-table --out "")
  set_tests_properties(mpi.fail_at.${name}.np3 PROPERTIES LABELS mpi TIMEOUT 60
                       ENVIRONMENT "${TETVR_MPI_ENV};TETVR_FAIL_AT=${stage}"
                       PASS_REGULAR_EXPRESSION "expect_failure: passed")
endforeach()
add_test(NAME mpi.killed_rank
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/killed_rank.sh $<TARGET_FILE:tetvr_cli> ${MPIEXEC_EXECUTABLE}
                 ${PROJECT_SOURCE_DIR}/../shared/data/vtk_post_small/post.vtk)
set_tests_properties(mpi.killed_rank PROPERTIES LABELS mpi TIMEOUT 60 ENVIRONMENT "${TETVR_MPI_ENV}" PROCESSORS 2
                     RUN_SERIAL TRUE PASS_REGULAR_EXPRESSION "killed_rank: passed")
# Threads under mpiexec: the same image bit for bit for any thread count.
add_test(NAME mpi.threads
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/threads_check.sh $<TARGET_FILE:tetvr_cli> ${MPIEXEC_EXECUTABLE}
                 ${PROJECT_SOURCE_DIR}/../shared/data ${CMAKE_CURRENT_BINARY_DIR}/output/threads)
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
