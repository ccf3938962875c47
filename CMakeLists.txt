cmake_minimum_required(VERSION 3.25)
project(xmpvo VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)

option(XMPVO_BUILD_TESTS "Build the GoogleTest suite" ON)

# Dependencies: all from Debian 12 packages.
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PkgConfig REQUIRED)
# pugixml's and OpenImageIO's CMake configs are unusable on Debian 12 without extra
# packages (OpenImageIO's names /usr/include/opencv4), so both come through pkg-config.
pkg_check_modules(PUGIXML REQUIRED IMPORTED_TARGET pugixml)
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)

set(XMPVO_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)

# The predicates' error bounds assume every operation rounds once (IEEE double, round to
# nearest): no contraction into FMA, no value-changing optimisation.
set(XMPVO_EXACT_FP_FLAGS -ffp-contract=off -fno-fast-math)
foreach(flags_var CMAKE_CXX_FLAGS CMAKE_CXX_FLAGS_${CMAKE_BUILD_TYPE})
  string(TOUPPER "${flags_var}" flags_var)
  if("${${flags_var}}" MATCHES "-ffast-math|-Ofast|-funsafe-math-optimizations|-fassociative-math")
    message(FATAL_ERROR "${flags_var} contains '${CMAKE_MATCH_0}', which breaks the exact "
                        "geometric predicates (engine/geometry/predicates.h); remove it")
  endif()
endforeach()

# Sanitizers for the whole build, e.g. -DXMPVO_SANITIZE=address,undefined (README, Reliability).
set(XMPVO_SANITIZE "" CACHE STRING "comma-separated -fsanitize= list (address,undefined), empty: none")
if(XMPVO_SANITIZE)
  string(REPLACE "," ";" XMPVO_SANITIZE_LIST "${XMPVO_SANITIZE}")
  # vptr off: oneTBB's flow graph downcasts its own tasks before their vptr is set
  # (tbb/detail/_flow_graph_impl.h), which UBSan reports in every job; not xmpvo code.
  add_compile_options(-fsanitize=${XMPVO_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  if("undefined" IN_LIST XMPVO_SANITIZE_LIST)
    add_compile_options(-fno-sanitize=vptr)
  endif()
  add_link_options(-fsanitize=${XMPVO_SANITIZE})
  # The runtime options (leak checks against .ci/lsan.supp, UBSan reports fatal) are
  # compiled into every executable, so plain ctest, and any run by hand, uses them.
  set(XMPVO_SANITIZER_DEFAULTS ${CMAKE_CURRENT_SOURCE_DIR}/cmake/sanitizer_defaults.cpp)
  set_source_files_properties(${XMPVO_SANITIZER_DEFAULTS} PROPERTIES COMPILE_DEFINITIONS
    "XMPVO_LSAN_SUPPRESSIONS=\"${CMAKE_CURRENT_SOURCE_DIR}/.ci/lsan.supp\"")
endif()

# Optional: `xmpvo run` shares a job's frames among MPI ranks (jobs/flythrough/mpi_frame_dispatcher.h).
# Without MPI the same binary runs every job in one process. Only MPI's C API is used; it is
# found as FindMPI's CXX component (this project enables no C compiler) with the C++
# bindings switched off (MPI_CXX_SKIP_MPICXX defines OMPI_SKIP_MPICXX and friends).
option(XMPVO_WITH_MPI "distribute xmpvo run over MPI ranks where MPI is found" ON)
set(XMPVO_HAVE_MPI OFF)
if(XMPVO_WITH_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    set(XMPVO_HAVE_MPI ON)
    message(STATUS "MPI ${MPI_CXX_VERSION} found: xmpvo run can be distributed with mpirun/srun")
  else()
    message(STATUS "MPI not found (install libopenmpi-dev): xmpvo run is single-process only")
  endif()
else()
  message(STATUS "XMPVO_WITH_MPI is OFF: xmpvo run is single-process only")
endif()

# Each folder is one library; sources are globbed so a new concept is a new file pair.
# Extra arguments are regular expressions of sources to leave out.
function(xmpvo_library name dir)
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  list(FILTER srcs EXCLUDE REGEX "(_test|_bench|_module|/main)\\.cpp$")
  foreach(exclude ${ARGN})
    list(FILTER srcs EXCLUDE REGEX "${exclude}")
  endforeach()
  add_library(${name} STATIC ${srcs})
  # Position-independent: the installed shared libxmpvo and the Python module are made of
  # the same objects (cmake/XmpvoInstall.cmake).
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_include_directories(${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${XMPVO_WARNINGS} ${XMPVO_EXACT_FP_FLAGS})
endfunction()

xmpvo_library(xmpvo_engine engine)
target_link_libraries(xmpvo_engine PUBLIC TBB::tbb PRIVATE embree PkgConfig::PUGIXML ZLIB::ZLIB)
# xmpvo/version.h, generated from project(VERSION): the one place the version is written.
configure_file(xmpvo/version.h.in ${CMAKE_BINARY_DIR}/include/xmpvo/version.h @ONLY)
target_include_directories(xmpvo_engine PUBLIC $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/include>)

xmpvo_library(xmpvo_render render)
target_link_libraries(xmpvo_render PUBLIC xmpvo_engine ${CMAKE_DL_LIBS} PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(xmpvo_render PRIVATE XMPVO_MODULE_DIR="${CMAKE_BINARY_DIR}")
# GCC notes that passing 32-byte vectors by value changed ABI in GCC 4.6; the compositor's
# vector helpers are always inlined, so no call crosses that ABI, and GCC 12 emits the note
# whatever a #pragma says.
target_compile_options(xmpvo_render PRIVATE -Wno-psabi)
# Where an installed library and executable find the module (cmake/XmpvoInstall.cmake).
set_source_files_properties(render/image_io.cpp PROPERTIES COMPILE_DEFINITIONS
  "XMPVO_INSTALL_MODULE_DIR=\"${CMAKE_INSTALL_FULL_LIBDIR}/xmpvo\";XMPVO_INSTALL_LIBDIR=\"${CMAKE_INSTALL_LIBDIR}\"")

# OpenImageIO is loaded on first use from this module: linked into every binary, its
# hundreds of shared libraries would cost each process CPU time at start
# (render/image_io.h, docs/design-notes.md).
add_library(xmpvo_image_io MODULE render/image_io_module.cpp)
target_include_directories(xmpvo_image_io PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(xmpvo_image_io PRIVATE ${XMPVO_WARNINGS})
target_link_libraries(xmpvo_image_io PRIVATE PkgConfig::OIIO)
set_target_properties(xmpvo_image_io PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# The flythrough, bench and cli libraries and the xmpvo executable.
include(cmake/XmpvoProducts.cmake)

# The stable facade (xmpvo/xmpvo.h): mesh, sort, audit, render, run a job.
xmpvo_library(xmpvo_api xmpvo)
target_link_libraries(xmpvo_api PUBLIC xmpvo_flythrough)

# The cost of one segment integral (TransferFunction::Integrate), per kind of segment.
add_executable(xmpvo_tf_bench render/transfer_function_bench.cpp)
target_compile_options(xmpvo_tf_bench PRIVATE ${XMPVO_WARNINGS})
target_link_libraries(xmpvo_tf_bench PRIVATE xmpvo_render)

# Optional: VTK's vtkCellCenterDepthSort timed against xmpvo (Debian's libvtk9-dev). Never
# required; configure with -DXMPVO_WITH_VTK=OFF to skip it even where VTK is installed.
option(XMPVO_WITH_VTK "Build xmpvo_vtk_bench when VTK is found" ON)
if(XMPVO_WITH_VTK)
  find_package(VTK 9 QUIET COMPONENTS CommonCore CommonDataModel RenderingCore)
  if(VTK_FOUND)
    add_executable(xmpvo_vtk_bench jobs/bench/vtk_depth_sort_bench.cpp)
    target_link_libraries(xmpvo_vtk_bench PRIVATE xmpvo_bench ${VTK_LIBRARIES})
    vtk_module_autoinit(TARGETS xmpvo_vtk_bench MODULES ${VTK_LIBRARIES})
    message(STATUS "VTK ${VTK_VERSION} found: building xmpvo_vtk_bench")
  endif()
endif()

if(XMPVO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*_test.cpp)
  add_executable(xmpvo_tests ${test_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/tests/tbb_shutdown.cpp)
  target_compile_options(xmpvo_tests PRIVATE ${XMPVO_WARNINGS})
  target_link_libraries(xmpvo_tests PRIVATE xmpvo_api xmpvo_bench GTest::gtest_main)
  # Tests find ../shared/meshes and the xmpvo binary through these.
  target_compile_definitions(xmpvo_tests PRIVATE
    XMPVO_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    XMPVO_BINARY="$<TARGET_FILE:xmpvo>")
  add_dependencies(xmpvo_tests xmpvo)
  # The exactness guards themselves (README, Reliability): -ffast-math is refused at
  # configure time and by predicates.cpp.
  add_test(NAME ExactnessGuards.CMakeRefusesFastMath
           COMMAND ${CMAKE_COMMAND} -S ${CMAKE_CURRENT_SOURCE_DIR} -B ${CMAKE_BINARY_DIR}/fast_math_probe
                   -DCMAKE_CXX_FLAGS=-ffast-math -DXMPVO_BUILD_TESTS=OFF -DXMPVO_WITH_MPI=OFF -DXMPVO_WITH_VTK=OFF)
  set_tests_properties(ExactnessGuards.CMakeRefusesFastMath PROPERTIES
                       PASS_REGULAR_EXPRESSION "contains '-ffast-math', which breaks the exact")
  add_test(NAME ExactnessGuards.PredicatesRefuseFastMath
           COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -ffast-math -fsyntax-only -I${CMAKE_CURRENT_SOURCE_DIR}
                   ${CMAKE_CURRENT_SOURCE_DIR}/engine/geometry/predicates.cpp)
  set_tests_properties(ExactnessGuards.PredicatesRefuseFastMath PROPERTIES
                       PASS_REGULAR_EXPRESSION "must not be compiled with -ffast-math")
  # The sanitizer run can fail: one deliberate leak (inside a parallel loop, so the
  # dependencies' suppressions are shown not to hide ours), overflow and heap overflow,
  # each of which must be reported (tests/tools/sanitizer_probe.cpp).
  if(XMPVO_SANITIZE)
    add_executable(xmpvo_sanitizer_probe tests/tools/sanitizer_probe.cpp)
    target_link_libraries(xmpvo_sanitizer_probe PRIVATE xmpvo_engine)
    set(xmpvo_probes)
    if("address" IN_LIST XMPVO_SANITIZE_LIST)
      list(APPEND xmpvo_probes "LeakInAParallelLoopIsReported|leak-in-parallel|detected memory leaks"
                               "HeapOverflowStops|heap-overflow|heap-buffer-overflow")
    endif()
    if("undefined" IN_LIST XMPVO_SANITIZE_LIST)
      list(APPEND xmpvo_probes "SignedOverflowStops|overflow|runtime error: signed integer overflow")
    endif()
    foreach(probe ${xmpvo_probes})
      string(REPLACE "|" ";" probe "${probe}")
      list(GET probe 0 name)
      list(GET probe 1 mode)
      list(GET probe 2 report)
      add_test(NAME SanitizerProbe.${name} COMMAND xmpvo_sanitizer_probe ${mode})
      set_tests_properties(SanitizerProbe.${name} PROPERTIES PASS_REGULAR_EXPRESSION "${report}"
                           FAIL_REGULAR_EXPRESSION "without a report")
    endforeach()
  endif()
  include(GoogleTest)
  gtest_discover_tests(xmpvo_tests WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
  # Images against an independent NumPy ray caster (Debian's python3-numpy); skipped with a
  # message when NumPy is missing.
  add_test(NAME numpy_reference
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/tools/check_against_numpy.py
                   $<TARGET_FILE:xmpvo>)
  set_tests_properties(numpy_reference PROPERTIES SKIP_RETURN_CODE 77)
  # tools/order_contrast.py (how much ordering shows in a job's frames), standard library only.
  add_test(NAME order_contrast_tool
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/tools/check_order_contrast.py
                   $<TARGET_FILE:xmpvo>)
  # tools/contact_sheet.py (a job's previews tiled into one PNG), standard library only.
  add_test(NAME contact_sheet_tool
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/tools/check_contact_sheet.py
                   $<TARGET_FILE:xmpvo>)
endif()

# Install rules, the CMake package, pkg-config and the consumer example's test.
include(cmake/XmpvoInstall.cmake)

# The Python module (python/): pybind11 from Debian's pybind11-dev, for Debian's python3
# (where python3-numpy and python3-pybind11 are), not another python3 first on PATH.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
set(xmpvo_python_default ${pybind11_FOUND})
if(XMPVO_SANITIZE MATCHES "address")
  # An ASan-built module cannot load into Debian's uninstrumented python3 (the ASan runtime
  # must come first in the process), so a sanitizer build leaves Python out by default.
  set(xmpvo_python_default OFF)
endif()
option(XMPVO_WITH_PYTHON "Build the Python module when pybind11 is found" ${xmpvo_python_default})
if(XMPVO_WITH_PYTHON)
  add_subdirectory(python)
endif()

# The sanitizer runtime options in every executable of a sanitizer build.
if(XMPVO_SANITIZE)
  get_property(xmpvo_targets DIRECTORY PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t ${xmpvo_targets})
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "EXECUTABLE")
      target_sources(${t} PRIVATE ${XMPVO_SANITIZER_DEFAULTS})
    endif()
  endforeach()
endif()
