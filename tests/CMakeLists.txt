find_package(GTest REQUIRED)
include(GoogleTest)
set(TEST_DEFS TETVR_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
              TETVR_TEST_OUTPUT="${CMAKE_CURRENT_BINARY_DIR}/output"
              TETVR_CLI="$<TARGET_FILE:tetvr_cli>")

# The independent float64 reference integrator, for the tests only.
add_library(tetvr_reference STATIC reference/reference_integrator.cpp)
target_include_directories(tetvr_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr_reference PUBLIC tetvr)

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
