# SPDX-License-Identifier: Apache-2.0
# A program outside the xmpvo tree: configure with -DCMAKE_PREFIX_PATH=<xmpvo's prefix>.
cmake_minimum_required(VERSION 3.25)
project(xmpvo_consumer LANGUAGES CXX)
find_package(xmpvo 0.1 CONFIG REQUIRED)
add_executable(xmpvo_consumer main.cpp)
target_link_libraries(xmpvo_consumer PRIVATE xmpvo::xmpvo)
