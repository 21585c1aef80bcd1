# contactgen's CMake package.
#
#   find_package(contactgen CONFIG REQUIRED)   # contactgen_DIR: `python -c "import contactgen.resources as r; print(r.cmake_dir())"`
#   # or: add_subdirectory(path/to/contactgen)  (the repository)
#   contactgen_add_scene(my_scene scenes/my_scene.toml [SINGLE])
#   target_link_libraries(firmware PRIVATE my_scene)
#
# See contactgen.cmake for what contactgen_add_scene does.
include("${CMAKE_CURRENT_LIST_DIR}/contactgen.cmake")
set(contactgen_FOUND TRUE)
