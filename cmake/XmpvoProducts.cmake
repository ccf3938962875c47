# SPDX-License-Identifier: Apache-2.0
# The three products built from jobs/, each its own library, and the thin executable in
# apps/ (included from the top-level CMakeLists.txt, after xmpvo_render, before the facade).
# Dependencies run one way, and the ctest layer_dependencies (cmake/CheckLayers.cmake)
# keeps the includes to it:
#   engine <- render <- {flythrough, bench} <- cli <- apps
# bench may use flythrough (a benchmark times the pipeline: path_benchmark), never the reverse.

# A source at the top of jobs/, or in a folder of jobs/ that is no product, would be built
# into nothing: stop here and name it rather than drop it.
file(GLOB xmpvo_jobs_entries CONFIGURE_DEPENDS LIST_DIRECTORIES true RELATIVE
     ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/jobs/*)
set(xmpvo_jobs_orphans)
foreach(entry ${xmpvo_jobs_entries})
  if(NOT entry MATCHES "^jobs/(flythrough|bench|cli)$" AND NOT entry MATCHES "/README\\.md$")
    list(APPEND xmpvo_jobs_orphans ${entry})
  endif()
endforeach()
if(xmpvo_jobs_orphans)
  list(JOIN xmpvo_jobs_orphans "\n  " orphans)
  message(FATAL_ERROR "These belong to no library (jobs/ holds only flythrough/, bench/ "
    "and cli/); move each into one of them, or apps/ for an executable:\n  ${orphans}")
endif()

# The flythrough pipeline: job files, the flow graph, frame ranges and dispatch, manifests,
# progress; the MPI frame dispatcher beside it, built only where MPI is found.
if(XMPVO_HAVE_MPI)
  xmpvo_library(xmpvo_flythrough jobs/flythrough)
  target_link_libraries(xmpvo_flythrough PRIVATE MPI::MPI_CXX)
  # Public, so that the tests know whether to run their mpirun cases.
  target_compile_definitions(xmpvo_flythrough PUBLIC XMPVO_HAVE_MPI=1)
else()
  xmpvo_library(xmpvo_flythrough jobs/flythrough "/mpi_frame_dispatcher\\.cpp$")
endif()
# nlohmann is public: render/json_reader.h, which job files and manifests use, includes it.
target_link_libraries(xmpvo_flythrough PUBLIC xmpvo_render nlohmann_json::nlohmann_json)

# The research benchmarks: methods, the trade-off job, the stability suite, SVG charts.
xmpvo_library(xmpvo_bench jobs/bench)
target_link_libraries(xmpvo_bench PUBLIC xmpvo_flythrough xmpvo_render nlohmann_json::nlohmann_json)

# The command line: argument parsing and the subcommands.
xmpvo_library(xmpvo_cli jobs/cli)
target_link_libraries(xmpvo_cli PUBLIC xmpvo_flythrough xmpvo_bench)

# The executable keeps its name and its place, build/xmpvo (tests and README use it).
add_executable(xmpvo apps/xmpvo/main.cpp)
target_compile_options(xmpvo PRIVATE ${XMPVO_WARNINGS})
target_link_libraries(xmpvo PRIVATE xmpvo_cli)
add_dependencies(xmpvo xmpvo_image_io)

if(XMPVO_BUILD_TESTS)
  enable_testing()
  add_test(NAME layer_dependencies
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/CheckLayers.cmake)
endif()
