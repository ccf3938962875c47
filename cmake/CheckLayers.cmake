# SPDX-License-Identifier: Apache-2.0
# ctest layer_dependencies: includes follow engine <- render <- {flythrough, bench} <- cli
# <- apps; bench may use flythrough (a benchmark times the pipeline), never the reverse.
# Run as: cmake -DSOURCE_DIR=<repo> -P cmake/CheckLayers.cmake
# Each rule: a folder, then the include prefixes its files must not use.
set(rules
  "engine|render/|jobs/|apps/|xmpvo/xmpvo.h"
  "render|jobs/|apps/|xmpvo/xmpvo.h"
  "jobs/flythrough|jobs/cli/|jobs/bench/|apps/"
  "jobs/bench|jobs/cli/|apps/"
  "jobs/cli|apps/")
set(violations)
set(checked 0)
foreach(rule ${rules})
  string(REPLACE "|" ";" parts "${rule}")
  list(POP_FRONT parts dir)
  file(GLOB_RECURSE files RELATIVE ${SOURCE_DIR} ${SOURCE_DIR}/${dir}/*.h
       ${SOURCE_DIR}/${dir}/*.cpp ${SOURCE_DIR}/${dir}/*.h.in)
  foreach(f ${files})
    math(EXPR checked "${checked} + 1")
    file(STRINGS ${SOURCE_DIR}/${f} includes REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
    foreach(line ${includes})
      foreach(bad ${parts})
        string(REPLACE "." "\\." bad_re "${bad}")
        if(line MATCHES "#[ \t]*include[ \t]*\"${bad_re}")
          list(APPEND violations "${f}: ${line} (${dir}/ must not include ${bad})")
        endif()
      endforeach()
    endforeach()
  endforeach()
endforeach()
if(checked EQUAL 0)
  message(FATAL_ERROR "no sources found under ${SOURCE_DIR}")
endif()
if(violations)
  list(JOIN violations "\n  " text)
  message(FATAL_ERROR "includes against engine <- render <- {flythrough, bench} <- cli <- apps:\n  ${text}")
endif()
message(STATUS "${checked} files follow engine <- render <- {flythrough, bench} <- cli <- apps")
