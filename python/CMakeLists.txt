# SPDX-License-Identifier: Apache-2.0
# The Python package xmpvo: xmpvo/__init__.py and the extension _xmpvo (the static library
# inside, so the package needs no libxmpvo.so), with the image IO module beside it, where
# render/image_io.cpp looks first for code loaded from a shared object.
pybind11_add_module(_xmpvo bindings.cpp)
target_link_libraries(_xmpvo PRIVATE xmpvo_api)
target_compile_options(_xmpvo PRIVATE ${XMPVO_WARNINGS})
set(pkg ${CMAKE_BINARY_DIR}/python/xmpvo)
set_target_properties(_xmpvo PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${pkg})
add_custom_command(TARGET _xmpvo POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/xmpvo/__init__.py
          $<TARGET_FILE:xmpvo_image_io> ${pkg}/)
add_dependencies(_xmpvo xmpvo_image_io)

# Debian's python3 finds packages under <prefix>/lib/python3.X/dist-packages.
set(XMPVO_PYTHON_INSTALL_DIR
    "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages/xmpvo"
    CACHE STRING "where cmake --install puts the Python package (relative to the prefix)")
install(TARGETS _xmpvo LIBRARY DESTINATION ${XMPVO_PYTHON_INSTALL_DIR})
install(TARGETS xmpvo_image_io LIBRARY DESTINATION ${XMPVO_PYTHON_INSTALL_DIR})
install(FILES xmpvo/__init__.py DESTINATION ${XMPVO_PYTHON_INSTALL_DIR})

if(XMPVO_BUILD_TESTS)
  add_test(NAME python_tests
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  # Only the built package on the path: the tests must not need the CLI.
  set_tests_properties(python_tests PROPERTIES TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;XMPVO_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()

if(XMPVO_BUILD_TESTS)
  # The README's `pip install --no-build-isolation .` into a venv from a copy of the source
  # tree, reusing this build folder, then the README's Python example outside the tree;
  # skipped (77) without python3-venv or SPX.
  add_test(NAME python_pip_install
           COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/tools/pip_install_check.py
                   ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
  set_tests_properties(python_pip_install PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()
