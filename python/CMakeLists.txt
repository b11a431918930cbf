# The Python extension tetvr._tetvr (nanobind), built by scikit-build-core
# from the repository's pyproject.toml (`pip install .`).
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)
nanobind_add_module(_tetvr NB_STATIC src/module.cpp)
target_link_libraries(_tetvr PRIVATE tetvr tetvr_mpi)
target_compile_definitions(_tetvr PRIVATE TETVR_PY_MPI=1 TETVR_VERSION="${PROJECT_VERSION}")
install(TARGETS _tetvr LIBRARY DESTINATION tetvr)
