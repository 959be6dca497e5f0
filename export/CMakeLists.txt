# Developer build of motionopt's FMU C code outside Python (the toolbox itself calls the C compiler
# directly; see toolbox/motionopt/export/fmu/build.py). Needs a generated mo_config.h, e.g. the one
# in the sources/ folder of any exported FMU:
#
#   cmake -S export -B build -DMO_CONFIG_DIR=<unzipped.fmu>/sources -DFMI_HEADERS=<dir> [-DMO_SANITIZE=ON]
#   cmake --build build
#
# FMI_HEADERS holds fmi2Functions.h and fmi3Functions.h (fmpy ships them:
#   python -c "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))").
# Targets: mo_fmi2 and mo_fmi3 (the FMU shared libraries for that configuration) and mo_check
# (the sanitizer host program of export/tests/mo_check.c).
cmake_minimum_required(VERSION 3.15)
project(motionopt_fmu C)

set(MO_CONFIG_DIR "" CACHE PATH "folder with the generated mo_config.h")
set(FMI_HEADERS "" CACHE PATH "folder with the FMI 2.0 and 3.0 standard headers")
option(MO_SANITIZE "build with -fsanitize=address,undefined" OFF)

if(NOT EXISTS "${MO_CONFIG_DIR}/mo_config.h")
  message(FATAL_ERROR "MO_CONFIG_DIR must contain mo_config.h (take it from an exported FMU's sources/)")
endif()
if(NOT EXISTS "${FMI_HEADERS}/fmi2Functions.h" OR NOT EXISTS "${FMI_HEADERS}/fmi3Functions.h")
  message(FATAL_ERROR "FMI_HEADERS must contain fmi2Functions.h and fmi3Functions.h")
endif()

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_VISIBILITY_PRESET hidden)
add_compile_options(-Wall -Wextra -Werror)
if(MO_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
include_directories(${MO_CONFIG_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/src ${FMI_HEADERS})

set(MO_COMMON src/mo_model.c src/mo_table.c)
foreach(version 2 3)
  add_library(mo_fmi${version} SHARED src/mo_fmi${version}.c ${MO_COMMON})
  set_target_properties(mo_fmi${version} PROPERTIES PREFIX "")
  target_link_libraries(mo_fmi${version} m)
endforeach()

add_executable(mo_check tests/mo_check.c src/mo_fmi2.c src/mo_fmi3.c ${MO_COMMON})
target_link_libraries(mo_check m)
