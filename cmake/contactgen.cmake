# contactgen_add_scene(<target> <scene.toml> [SINGLE] [OUTPUT_DIR dir] [PROFILE full|track|plan])
#
# Runs the generator at build time (when the scene file or the templates
# change) and builds a static library <target> of the scene's generated C and
# the runtime (every runtime/cc_*.c, sorted). Linking <target> gives the
# include directories of the generated header and of the runtime's headers,
# -DCC_SINGLE for a SINGLE (float) build, C99 without extensions (-std=c99:
# no fused multiply-adds) and libm. The generated files go to
# OUTPUT_DIR/NAME/ (and NAME_f32/ for SINGLE, which compiles NAME/'s text in float), by default
# ${CMAKE_CURRENT_BINARY_DIR}/contactgen/<target>/. Properties of <target>:
# CONTACTGEN_PREFIX (the C prefix, NAME or NAME_f32), CONTACTGEN_DIR (the
# generated directory).
#
# Firmware profiles (docs/embedded.md, "Firmware profiles"): PROFILE, by default the cache
# variable CONTACTGEN_PROFILE (full): track builds the runtime without the planner
# (cc_phase_plan*.c, cc_phase_size.c left out: a call of cc_plan fails to link), the force-cap
# LP and the consistent mode (-DCC_PROFILE_TRACK, PUBLIC: the firmware's files see the same
# options); plan without the LP (-DCC_PROFILE_PLAN). Both compile the library -Os (plan: and
# -fno-inline) with link-time optimisation where CMake supports it for the compiler, which
# the documented flash and stack figures need.
#
# The generator: the cache variable CONTACTGEN_EXECUTABLE, by default the
# `contactgen` command found next to this package (the virtual environment it
# is installed in, or the repository's .venv) or on PATH.
include_guard(GLOBAL)
if(CMAKE_VERSION VERSION_LESS 3.17)
  message(FATAL_ERROR "contactgen's CMake package needs CMake 3.17 or newer")
endif()

# the data next to this file: ../runtime and ../templates both in the
# repository and in an installed wheel (contactgen/cmake, contactgen/runtime)
get_filename_component(_contactgen_root "${CMAKE_CURRENT_LIST_DIR}/.." ABSOLUTE)
set(CONTACTGEN_RUNTIME_DIR "${_contactgen_root}/runtime" CACHE PATH "contactgen's runtime C")
set(CONTACTGEN_TEMPLATES_DIR "${_contactgen_root}/templates" CACHE PATH "contactgen's templates")
find_program(CONTACTGEN_EXECUTABLE contactgen
  HINTS "${_contactgen_root}/.venv/bin" "${_contactgen_root}/../../../../bin"
        "${_contactgen_root}/../../../../Scripts"
  DOC "the contactgen command (the generator)")
set(CONTACTGEN_PROFILE "full" CACHE STRING "firmware profile of contactgen's runtime: full, track or plan")
set_property(CACHE CONTACTGEN_PROFILE PROPERTY STRINGS full track plan)

# Refuse, at configure time, a path the generated build rules cannot quote: a CMake list
# separator (;) or a line break passes configure and breaks the build (Make and Ninja, as
# measured with CMake 3.25: tests/test_cmake.py); a backslash is an escape to CMake. ($, ",
# #, ' and spaces are quoted: they build.)
function(_contactgen_check_path what path)
  set(_bad "")
  string(FIND "${path}" ";" _i)
  if(_i GREATER -1)
    set(_bad "';' (a CMake list separator)")
  endif()
  foreach(_pair "\n|a newline" "\r|a carriage return" "\\|'\\' (a backslash, an escape to CMake)")
    string(FIND "${_pair}" "|" _bar)
    string(SUBSTRING "${_pair}" 0 ${_bar} _c)
    math(EXPR _bar "${_bar} + 1")
    string(SUBSTRING "${_pair}" ${_bar} -1 _why)
    string(FIND "${path}" "${_c}" _i)
    if(_i GREATER -1 AND NOT _bad)
      set(_bad "${_why}")
    endif()
  endforeach()
  if(_bad)
    string(REPLACE "\n" "\\n" _shown "${path}")
    string(REPLACE "\r" "\\r" _shown "${_shown}")
    message(FATAL_ERROR "contactgen_add_scene: the ${what} ${_shown} contains ${_bad}, which the generated "
      "build rules cannot quote: rename or move it")
  endif()
endfunction()

# The profile's options on the scene's library <target>: the macro (PUBLIC), -Os and LTO
function(_contactgen_profile target profile)
  if(profile STREQUAL "full")
    return()
  endif()
  string(TOUPPER "${profile}" _p)
  target_compile_definitions(${target} PUBLIC CC_PROFILE_${_p})
  if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE -Os $<$<STREQUAL:${profile},plan>:-fno-inline>)
  endif()
  include(CheckIPOSupported)
  check_ipo_supported(RESULT _ipo LANGUAGES C)
  if(_ipo)
    set_target_properties(${target} PROPERTIES INTERPROCEDURAL_OPTIMIZATION ON)
  else()
    message(STATUS "contactgen: no link-time optimisation for ${target} (profile ${profile}): "
      "its flash and stack are above docs/embedded.md's figures")
  endif()
endfunction()

function(contactgen_add_scene target scene)
  cmake_parse_arguments(PARSE_ARGV 2 ARG "SINGLE" "OUTPUT_DIR;PROFILE" "")
  if(ARG_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "contactgen_add_scene: unknown arguments ${ARG_UNPARSED_ARGUMENTS}")
  endif()
  if(NOT ARG_PROFILE)
    set(ARG_PROFILE "${CONTACTGEN_PROFILE}")
  endif()
  if(NOT ARG_PROFILE MATCHES "^(full|track|plan)$")
    message(FATAL_ERROR "contactgen_add_scene: PROFILE (or CONTACTGEN_PROFILE) is '${ARG_PROFILE}': "
      "use full, track or plan")
  endif()
  if(NOT CONTACTGEN_EXECUTABLE)
    message(FATAL_ERROR "contactgen_add_scene: no `contactgen` command found: "
      "pip install contactgen, or set -DCONTACTGEN_EXECUTABLE=/path/to/contactgen")
  endif()
  _contactgen_check_path("scene path" "${scene}") # as given (ABSOLUTE would split it at a ';')
  get_filename_component(scene "${scene}" ABSOLUTE)
  _contactgen_check_path("scene path" "${scene}")
  if(NOT EXISTS "${scene}")
    message(FATAL_ERROR "contactgen_add_scene: no scene file ${scene}")
  endif()
  # the C prefix, needed now for the file names: [scene] name = "..."
  file(READ "${scene}" _text)
  string(REGEX MATCH "\\[scene\\][^[]*[\r\n][ \t]*name[ \t]*=[ \t]*[\"']([A-Za-z_][A-Za-z0-9_]*)[\"']" _m "${_text}")
  if(NOT CMAKE_MATCH_1)
    message(FATAL_ERROR "contactgen_add_scene: ${scene} has no [scene] name = \"...\"")
  endif()
  set(prefix "${CMAKE_MATCH_1}")
  set(single_flag "")
  set(text_files "")
  if(ARG_SINGLE) # NAME_f32/ compiles NAME/'s C text in float: both are written
    set(prefix "${prefix}_f32")
    set(single_flag "--single")
  endif()
  if(ARG_OUTPUT_DIR)
    get_filename_component(out "${ARG_OUTPUT_DIR}" ABSOLUTE BASE_DIR "${CMAKE_CURRENT_BINARY_DIR}")
  else()
    set(out "${CMAKE_CURRENT_BINARY_DIR}/contactgen/${target}")
  endif()
  _contactgen_check_path("output directory" "${out}")
  set(gen "${out}/${prefix}")
  if(ARG_SINGLE)
    string(REGEX REPLACE "_f32$" "" _name "${prefix}")
    set(text_files "${out}/${_name}/${_name}.c" "${out}/${_name}/${_name}.h")
  endif()
  file(GLOB _templates CONFIGURE_DEPENDS "${CONTACTGEN_TEMPLATES_DIR}/*.j2")
  add_custom_command(
    OUTPUT "${gen}/${prefix}.c" "${gen}/${prefix}.h" ${text_files}
    COMMAND "${CONTACTGEN_EXECUTABLE}" generate "${scene}" --out "${out}" ${single_flag} --quiet
    DEPENDS "${scene}" ${_templates}
    COMMENT "contactgen: deriving ${prefix} from ${scene}"
    VERBATIM)
  file(GLOB _runtime CONFIGURE_DEPENDS "${CONTACTGEN_RUNTIME_DIR}/cc_*.c")
  list(SORT _runtime)
  if(ARG_PROFILE STREQUAL "track") # no planner: its files are not built
    list(FILTER _runtime EXCLUDE REGEX "/cc_phase_(plan[a-z_]*|size)\\.c$")
  endif()
  add_library(${target} STATIC "${gen}/${prefix}.c" ${_runtime})
  _contactgen_profile(${target} ${ARG_PROFILE})
  target_include_directories(${target} PUBLIC "${gen}" "${CONTACTGEN_RUNTIME_DIR}")
  if(ARG_SINGLE)
    target_compile_definitions(${target} PUBLIC CC_SINGLE)
  endif()
  set_target_properties(${target} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF
    CONTACTGEN_PREFIX "${prefix}" CONTACTGEN_DIR "${gen}" CONTACTGEN_PROFILE "${ARG_PROFILE}")
  if(NOT MSVC)
    target_link_libraries(${target} PUBLIC m)
  endif()
endfunction()
