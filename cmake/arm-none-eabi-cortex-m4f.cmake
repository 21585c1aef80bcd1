# Toolchain file: Cortex-M4F (hardware single precision) with arm-none-eabi-gcc and picolibc.
#   cmake -DCMAKE_TOOLCHAIN_FILE=<contactgen>/cmake/arm-none-eabi-cortex-m4f.cmake ...
# Debian: apt-get install gcc-arm-none-eabi picolibc-arm-none-eabi. Use a SINGLE scene
# (contactgen_add_scene(... SINGLE)): the FPU has no double. The memory map and the start-up
# code are the board's: give a linker script, or for QEMU's mps2-an386 with picolibc's
# semihosting crt0 see cmake/example/CMakeLists.txt (CONTACTGEN_QEMU_MPS2).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_AR arm-none-eabi-ar)
set(CMAKE_RANLIB arm-none-eabi-ranlib)
# a bare-metal link needs a memory map: check the compiler on a static library
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(CONTACTGEN_MCU_FLAGS "-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16")
set(CMAKE_C_FLAGS_INIT "${CONTACTGEN_MCU_FLAGS} -ffunction-sections -fdata-sections --specs=picolibc.specs")
set(CMAKE_ASM_FLAGS_INIT "${CONTACTGEN_MCU_FLAGS}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-Wl,--gc-sections")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
