# SPDX-License-Identifier: Apache-2.0
# ctest's consumer_example: installs the build into WORK_DIR/prefix, then configures,
# builds and runs examples/consumer against it with find_package(xmpvo), once with the
# shared and once with the static library.
file(REMOVE_RECURSE ${WORK_DIR})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    string(REPLACE ";" " " cmd "${ARGN}")
    message(FATAL_ERROR "${cmd} failed (${rc}):\n${out}")
  endif()
  message(STATUS "${out}")
endfunction()
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix)
foreach(static OFF ON)
  set(b ${WORK_DIR}/build_static_${static})
  run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer -B ${b}
      -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DXMPVO_USE_STATIC_LIBS=${static}
      -DCMAKE_BUILD_TYPE=Release)
  run(${CMAKE_COMMAND} --build ${b})
  # Run with the build tree's module out of reach: the installed one must be found.
  run(${CMAKE_COMMAND} -E env XMPVO_IMAGE_IO_MODULE= ${b}/xmpvo_consumer ${WORK_DIR}/frame_${static}.exr)
  if(NOT EXISTS ${WORK_DIR}/frame_${static}.exr)
    message(FATAL_ERROR "the consumer did not write ${WORK_DIR}/frame_${static}.exr")
  endif()
endforeach()
