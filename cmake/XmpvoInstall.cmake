# SPDX-License-Identifier: Apache-2.0
# The installed library: one libxmpvo (static and shared) made of the objects of the
# engine, render, flythrough, bench, cli and api libraries; headers under include/xmpvo/
# with their folders,
# so the rooted includes ("engine/util/status.h") work for consumers too; the image IO
# module in <libdir>/xmpvo, where the library looks for it; a CMake package and a
# pkg-config file.
include(CMakePackageConfigHelpers)

set(xmpvo_parts xmpvo_engine xmpvo_render xmpvo_flythrough xmpvo_bench xmpvo_cli xmpvo_api)
set(xmpvo_objects)
foreach(part ${xmpvo_parts})
  list(APPEND xmpvo_objects $<TARGET_OBJECTS:${part}>)
endforeach()
add_library(xmpvo_static STATIC ${xmpvo_objects})
add_library(xmpvo_shared SHARED ${xmpvo_objects})
set(xmpvo_private_deps embree PkgConfig::PUGIXML ZLIB::ZLIB ${CMAKE_DL_LIBS})
if(XMPVO_HAVE_MPI)
  list(APPEND xmpvo_private_deps MPI::MPI_CXX)
endif()
foreach(lib xmpvo_static xmpvo_shared)
  string(REPLACE "xmpvo_" "" kind ${lib})
  set_target_properties(${lib} PROPERTIES OUTPUT_NAME xmpvo EXPORT_NAME ${kind})
  target_include_directories(${lib} INTERFACE
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/xmpvo>)
  target_compile_features(${lib} INTERFACE cxx_std_20)
  target_link_libraries(${lib} PUBLIC TBB::tbb nlohmann_json::nlohmann_json
                               PRIVATE ${xmpvo_private_deps})
  if(XMPVO_SANITIZE)  # an instrumented library needs the sanitizer runtime in its consumers
    target_link_options(${lib} INTERFACE -fsanitize=${XMPVO_SANITIZE})
  endif()
endforeach()
set_target_properties(xmpvo_shared PROPERTIES VERSION ${PROJECT_VERSION}
                                              SOVERSION ${PROJECT_VERSION_MAJOR})

set(XMPVO_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/xmpvo)
install(TARGETS xmpvo_static xmpvo_shared EXPORT xmpvoTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS xmpvo RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS xmpvo_image_io LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/xmpvo)
foreach(dir engine render jobs)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${dir} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/xmpvo
          FILES_MATCHING PATTERN "*.h")
endforeach()
install(FILES ${PROJECT_SOURCE_DIR}/xmpvo/xmpvo.h ${CMAKE_BINARY_DIR}/include/xmpvo/version.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/xmpvo)
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE ${PROJECT_SOURCE_DIR}/NOTICE
        DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/xmpvo)
install(EXPORT xmpvoTargets NAMESPACE xmpvo:: DESTINATION ${XMPVO_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/xmpvoConfig.cmake.in
  ${CMAKE_BINARY_DIR}/xmpvoConfig.cmake INSTALL_DESTINATION ${XMPVO_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_BINARY_DIR}/xmpvoConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/xmpvoConfig.cmake ${CMAKE_BINARY_DIR}/xmpvoConfigVersion.cmake
        DESTINATION ${XMPVO_CMAKE_DIR})
set(XMPVO_PC_SANITIZE "")
if(XMPVO_SANITIZE)
  set(XMPVO_PC_SANITIZE " -fsanitize=${XMPVO_SANITIZE}")
endif()
configure_file(${PROJECT_SOURCE_DIR}/cmake/xmpvo.pc.in ${CMAKE_BINARY_DIR}/xmpvo.pc @ONLY)
install(FILES ${CMAKE_BINARY_DIR}/xmpvo.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# The consumer example, configured against a fresh install under the build folder.
if(XMPVO_BUILD_TESTS)
  add_test(NAME consumer_example
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR}
                   -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DWORK_DIR=${CMAKE_BINARY_DIR}/consumer_test
                   -P ${PROJECT_SOURCE_DIR}/cmake/ConsumerTest.cmake)
  set_tests_properties(consumer_example PROPERTIES TIMEOUT 300)
endif()
