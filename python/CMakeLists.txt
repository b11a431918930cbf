# The Python extension tetvr._tetvr (nanobind), built by scikit-build-core
# from the repository's pyproject.toml (`pip install .`).
#
# STABLE_ABI: on CPython >= 3.12 the extension is built for the stable ABI
# (one abi3 wheel for every later CPython; pyproject's wheel.py-api tags it);
# nanobind and scikit-build-core ignore it on older interpreters, which get a
# wheel for their own version (as 3.11 here).
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module ${SKBUILD_SABI_COMPONENT})
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)
nanobind_add_module(_tetvr NB_STATIC STABLE_ABI src/module.cpp src/geometry.cpp src/surfaces.cpp)
target_link_libraries(_tetvr PRIVATE tetvr)
# mpi4py communicators only where MPI was found (tetvr_mpi is built then):
# without it the module builds and `Renderer(comm=...)` says there is no MPI.
if(TARGET tetvr_mpi)
  target_link_libraries(_tetvr PRIVATE tetvr_mpi)
  set(TETVR_PY_MPI 1)
else()
  set(TETVR_PY_MPI 0)
endif()
target_compile_definitions(_tetvr PRIVATE TETVR_PY_MPI=${TETVR_PY_MPI} TETVR_VERSION="${PROJECT_VERSION}")
install(TARGETS _tetvr LIBRARY DESTINATION tetvr)

# Type stubs (nanobind's stubgen, from the built module) and the PEP 561
# marker, shipped in the wheel beside the module.
nanobind_add_stub(_tetvr_stub MODULE _tetvr OUTPUT _tetvr.pyi PYTHON_PATH $<TARGET_FILE_DIR:_tetvr>
                  DEPENDS _tetvr MARKER_FILE py.typed)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/_tetvr.pyi ${CMAKE_CURRENT_BINARY_DIR}/py.typed DESTINATION tetvr)
