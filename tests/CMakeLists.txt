find_package(GTest REQUIRED)
file(GLOB UNIT_SOURCES CONFIGURE_DEPENDS unit/*.cpp reference/*.cpp)
add_executable(tetvr_unit_tests ${UNIT_SOURCES})
target_include_directories(tetvr_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tetvr_unit_tests PRIVATE tetvr GTest::gtest_main tetvr_warnings)
target_compile_definitions(tetvr_unit_tests PRIVATE
  TETVR_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data"
  TETVR_TEST_OUTPUT="${CMAKE_CURRENT_BINARY_DIR}/output")
include(GoogleTest)
gtest_discover_tests(tetvr_unit_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
