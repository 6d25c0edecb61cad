cmake_minimum_required(VERSION 3.18)
project(floedem_kernel LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

# Portable bits by default: the same inputs give the same outputs on any x86-64 machine.
option(FLOEDEM_NATIVE "Tune for the build machine (-march=native); results may change in the last bits" OFF)
set(FLOEDEM_FLAGS -O3 -fno-fast-math -ffp-contract=off)
if(FLOEDEM_NATIVE)
  list(APPEND FLOEDEM_FLAGS -march=native)
endif()

find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
# std::thread (Threaded.h): the compiler's own threads library, nothing to install
set(THREADS_PREFER_PTHREAD_FLAG ON)
find_package(Threads REQUIRED)

# Eigen's headers: from the cmeel-eigen wheel (its prefix is not on CMake's search path by
# itself), else from the system (Debian's libeigen3-dev).
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import sys, os; print(';'.join(p for p in (os.path.join(d, 'cmeel.prefix') for d in sys.path) if os.path.isdir(p)))"
  OUTPUT_VARIABLE CMEEL_PREFIXES OUTPUT_STRIP_TRAILING_WHITESPACE)
list(APPEND CMAKE_PREFIX_PATH ${CMEEL_PREFIXES})
find_package(Eigen3 3.3 CONFIG REQUIRED NO_MODULE)

set(FLOEDEM_SOURCES
  cpp/Energy.cc cpp/Implicit.cc cpp/Integrator.cc cpp/Neighbours.cc cpp/Overlaps.cc cpp/Paths.cc
  cpp/Threaded.cc cpp/Simd_avx2.cc cpp/Simd_avx512.cc cpp/module.cc)
set(FLOEDEM_HEADERS
  cpp/ContactGeometry.h cpp/Contacts.h cpp/Energy.h cpp/Implicit.h cpp/Integrator.h
  cpp/Neighbours.h cpp/Overlaps.h
  cpp/Params.h cpp/Paths.h cpp/SimdKernels.h cpp/State.h cpp/Threaded.h)

# The SIMD paths: one translation unit per instruction set, picked at run time (Paths.cc), so
# the rest of the build stays generic. No -mfma: every path does the same IEEE operations.
set(FLOEDEM_AVX2_FLAGS "")
set(FLOEDEM_AVX512_FLAGS "")
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(FLOEDEM_AVX2_FLAGS -mavx2)
  set(FLOEDEM_AVX512_FLAGS -mavx512f)
  set_source_files_properties(cpp/Simd_avx2.cc PROPERTIES COMPILE_OPTIONS "${FLOEDEM_AVX2_FLAGS}")
  set_source_files_properties(cpp/Simd_avx512.cc PROPERTIES COMPILE_OPTIONS "${FLOEDEM_AVX512_FLAGS}")
endif()

# Kernel hash: the C++ sources and the flags that compiled them.
set(_hash_input "${FLOEDEM_FLAGS};${CMAKE_CXX_COMPILER_ID};Eigen ${Eigen3_VERSION}")
string(APPEND _hash_input ";avx2 ${FLOEDEM_AVX2_FLAGS};avx512 ${FLOEDEM_AVX512_FLAGS}")
foreach(f IN LISTS FLOEDEM_HEADERS FLOEDEM_SOURCES)
  file(SHA256 "${CMAKE_CURRENT_SOURCE_DIR}/${f}" _h)
  string(APPEND _hash_input ";${f}:${_h}")
endforeach()
string(SHA256 FLOEDEM_KERNEL_HASH "${_hash_input}")
string(SUBSTRING "${FLOEDEM_KERNEL_HASH}" 0 16 FLOEDEM_KERNEL_HASH)
string(REPLACE ";" " " FLOEDEM_FLAGS_STR "${FLOEDEM_FLAGS}")
file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/generated/kernel_hash.h"
  "#pragma once\n#define FLOEDEM_KERNEL_HASH \"${FLOEDEM_KERNEL_HASH}\"\n#define FLOEDEM_BUILD_FLAGS \"${FLOEDEM_FLAGS_STR}\"\n")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${FLOEDEM_SOURCES} ${FLOEDEM_HEADERS})

pybind11_add_module(_kernel ${FLOEDEM_SOURCES})
target_include_directories(_kernel PRIVATE cpp "${CMAKE_CURRENT_BINARY_DIR}/generated")
target_link_libraries(_kernel PRIVATE Eigen3::Eigen Threads::Threads)
# Replace CMake's per-configuration optimisation flags with ours.
set(CMAKE_CXX_FLAGS_RELEASE "")
target_compile_options(_kernel PRIVATE ${FLOEDEM_FLAGS} -Wall -Wextra)
install(TARGETS _kernel LIBRARY DESTINATION floedem)
# The config schema beside floedem.workflow.config_file, for the command line's --config.
install(FILES ../workflow/schemas/config.schema.yaml DESTINATION floedem/workflow)
