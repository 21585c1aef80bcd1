# add_subdirectory(<this repository>) makes contactgen_add_scene() available
# (cmake/contactgen.cmake); find_package(contactgen CONFIG) works on cmake/ too.
cmake_minimum_required(VERSION 3.17)
project(contactgen NONE)
include("${CMAKE_CURRENT_LIST_DIR}/cmake/contactgenConfig.cmake")
