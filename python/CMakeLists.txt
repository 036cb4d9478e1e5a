# `import arap`: the native part (_arap, pybind11) and the pure-Python package around it, laid
# out in the build folder as an importable package: PYTHONPATH=<build>/python.
# No link-time optimization: it gains nothing on three files and slows the link of the libraries.
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
pybind11_add_module(_arap MODULE src/module.cpp src/solver.cpp src/render.cpp)
target_link_libraries(_arap PRIVATE arap_apps arap_render arap_io arap_warnings)
set(arap_package_dir ${CMAKE_CURRENT_BINARY_DIR}/arap)
set_target_properties(_arap PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${arap_package_dir})
foreach(file __init__.py __init__.pyi batch.py batch.pyi py.typed)
  configure_file(arap/${file} ${arap_package_dir}/${file} COPYONLY)
endforeach()

if(ARAP_BUILD_TESTS)
  # The pytest suite (tests/python), against this build's module and CLI.
  add_test(NAME python_module
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/tests/python)
  set_tests_properties(python_module PROPERTIES
    LABELS python
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};ARAP_CLI=$<TARGET_FILE:arap>;PYTHONDONTWRITEBYTECODE=1")
endif()
