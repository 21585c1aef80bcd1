# embedded/fw_example.c built with contactgen's CMake package: the paper's scene in float,
# for the host or (with -DCMAKE_TOOLCHAIN_FILE=../arm-none-eabi-cortex-m4f.cmake) the M4F.
#   cmake -S cmake/example -B build/fw [-DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi-cortex-m4f.cmake]
#   cmake --build build/fw && ./build/fw/fw_example; echo $?   # the plan's status: 0
# On the M4F the program runs under QEMU: see CONTACTGEN_QEMU_MPS2 below.
# With -DCONTACTGEN_PROFILE=track (docs/embedded.md, "Firmware profiles") only the tracking
# firmware embedded/fw_track.c is built (fw_example plans: it would not link); with plan or
# full both are.
cmake_minimum_required(VERSION 3.17)
project(contactgen_fw_example C)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE MinSizeRel CACHE STRING "build type (firmware: -Os)" FORCE)
endif()

# the package: an installed one (contactgen_DIR), else this repository's
find_package(contactgen CONFIG QUIET)
if(NOT contactgen_FOUND)
  include("${CMAKE_CURRENT_LIST_DIR}/../contactgenConfig.cmake")
endif()
get_filename_component(REPO "${CMAKE_CURRENT_LIST_DIR}/../.." ABSOLUTE)
set(CONTACTGEN_EXAMPLE_SCENE "${REPO}/scenes/paper_pr.toml" CACHE FILEPATH "the scene")

contactgen_add_scene(paper_pr_f32 "${CONTACTGEN_EXAMPLE_SCENE}" SINGLE)
set(warn -Wall -Wextra -pedantic -Werror -Wdouble-promotion -Wfloat-conversion)
target_compile_options(paper_pr_f32 PRIVATE ${warn})
set(fw_programs fw_track)
if(NOT CONTACTGEN_PROFILE STREQUAL "track")
  list(APPEND fw_programs fw_example)
endif()
foreach(fw ${fw_programs})
  add_executable(${fw} "${REPO}/embedded/${fw}.c")
  target_link_libraries(${fw} PRIVATE paper_pr_f32)
  target_compile_options(${fw} PRIVATE ${warn})
  set_target_properties(${fw} PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
endforeach()

if(CMAKE_SYSTEM_PROCESSOR STREQUAL "arm" AND CMAKE_C_COMPILER_ID STREQUAL "GNU")
  # QEMU mps2-an386: picolibc's semihosting start-up (vector table, FPU, exit status),
  # its memory map, and no heap (a call to an allocator fails to link)
  option(CONTACTGEN_QEMU_MPS2 "link for QEMU's mps2-an386 with semihosting" ON)
  if(CONTACTGEN_QEMU_MPS2)
    foreach(fw ${fw_programs})
      target_link_options(${fw} PRIVATE --oslib=semihost --crt0=semihost
        -Wl,--defsym=__flash=0x00000000 -Wl,--defsym=__flash_size=0x400000
        -Wl,--defsym=__ram=0x20000000 -Wl,--defsym=__ram_size=0x400000
        -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free -Wl,-Map=${fw}.map)
      set_target_properties(${fw} PROPERTIES SUFFIX ".elf")
    endforeach()
  endif()
endif()
