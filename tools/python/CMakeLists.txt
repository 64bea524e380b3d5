# `import uavcov` (docs/python.md): a pybind11 extension (Debian's pybind11-dev) over the CLI's
# library, and the package's Python files, in build/python/uavcov (PYTHONPATH=build/python).
# Python3 is found at the top (CMakeLists.txt).
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)
pybind11_add_module(uavcov_python module.cpp env.cpp fleet.cpp)
target_link_libraries(uavcov_python PRIVATE uavcov_cli)
set_target_properties(uavcov_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/uavcov)
set(UAVCOV_PY_FILES uavcov/__init__.py uavcov/cdr.py)
foreach(f ${UAVCOV_PY_FILES})
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/${f} ${CMAKE_BINARY_DIR}/python/${f} COPYONLY)
endforeach()
# The fleet's IDL beside the package: cdr.py reads the types from it (docs/python.md).
configure_file(${PROJECT_SOURCE_DIR}/idl/uavcov.idl ${CMAKE_BINARY_DIR}/python/uavcov/uavcov.idl COPYONLY)
