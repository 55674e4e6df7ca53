cmake_minimum_required(VERSION 3.25)
project(centridem VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(CENTRIDEM_NATIVE "Tune for this machine's CPU (-march=native); off for portable builds" OFF)
option(CENTRIDEM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CENTRIDEM_BUILD_BENCH "Build the Google Benchmark targets" ON)
# The hardening build of `make test` (clang): everything under AddressSanitizer and
# UndefinedBehaviorSanitizer, any undefined behaviour fatal; with CENTRIDEM_FUZZ also the
# libFuzzer targets in fuzz/ (the library gets libFuzzer's coverage instrumentation).
option(CENTRIDEM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CENTRIDEM_FUZZ "Build the libFuzzer targets (clang, with CENTRIDEM_SANITIZE)" OFF)
if(CENTRIDEM_SANITIZE)
  set(CENTRIDEM_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  # Instrumented code defeats some `omp simd` loops; clang would warn about each.
  add_compile_options(${CENTRIDEM_SANITIZER_FLAGS} -Wno-pass-failed)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
# MPI only spreads sweeps over ranks (docs/sweep.md); without it sweeps run on one machine.
find_package(MPI COMPONENTS CXX)

# The build's version and git commit, regenerated at every build so the commit is never stale.
add_custom_target(centridem_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/generated/centridem/version.hpp
          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/generated/centridem/version.hpp)

file(GLOB_RECURSE CENTRIDEM_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/centridem/*.cpp)
add_library(centridem_lib STATIC ${CENTRIDEM_SOURCES})
add_dependencies(centridem_lib centridem_version)
target_include_directories(centridem_lib PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
# Floating point without errno or trap semantics (values are unchanged): sqrt becomes one
# instruction and guarded divisions become selects, so the contact loop vectorises. No fused
# multiply-adds, which round differently: the kernel's AVX-512 variant, whose instruction set
# has them, then gives the same bits as the others (GCC contracts by default even in ISO mode).
target_compile_options(centridem_lib PUBLIC -Wall -Wextra -Wpedantic -fno-math-errno -fno-trapping-math -ffp-contract=off)
# The contact kernel's second AVX-512 variant uses the hardware's gathers, which GCC's generic
# tuning replaces by scalar loads (src/centridem/engine/pair_kernel_avx512.cpp says why). The
# tuning names are GCC's own and have changed between versions: the first one this compiler
# takes is used, and without any the variant still works, only slower.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  include(CheckCXXCompilerFlag)
  foreach(tune IN ITEMS "use_gather_2parts,use_gather_4parts,use_gather_8parts"
                        "use_gather_2parts,use_gather_4parts,use_gather")
    string(MAKE_C_IDENTIFIER "${tune}" tune_id)
    check_cxx_compiler_flag("-mtune-ctrl=${tune}" CENTRIDEM_TUNE_${tune_id})
    if(CENTRIDEM_TUNE_${tune_id})
      set_source_files_properties(${CMAKE_SOURCE_DIR}/src/centridem/engine/pair_kernel_avx512_gather.cpp PROPERTIES
                                  COMPILE_OPTIONS "-mtune-ctrl=${tune}")
      break()
    endif()
  endforeach()
endif()
target_compile_definitions(centridem_lib PUBLIC CENTRIDEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
if(CENTRIDEM_NATIVE)
  target_compile_options(centridem_lib PUBLIC -march=native)
endif()
target_link_libraries(centridem_lib PUBLIC fmt::fmt nlohmann_json::nlohmann_json PkgConfig::TOMLPP OpenMP::OpenMP_CXX)
if(MPI_CXX_FOUND)
  target_link_libraries(centridem_lib PUBLIC MPI::MPI_CXX)
  target_compile_definitions(centridem_lib PUBLIC CENTRIDEM_HAVE_MPI=1)
endif()

file(GLOB CENTRIDEM_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/app/*.cpp)
add_executable(centridem ${CENTRIDEM_APP_SOURCES})
target_link_libraries(centridem PRIVATE centridem_lib CLI11::CLI11)
set_target_properties(centridem PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(CENTRIDEM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB CENTRIDEM_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/*.cpp)
  add_executable(centridem_tests ${CENTRIDEM_TESTS})
  target_link_libraries(centridem_tests PRIVATE centridem_lib GTest::gtest GTest::gtest_main)
  target_compile_definitions(centridem_tests PRIVATE CENTRIDEM_EXE="$<TARGET_FILE:centridem>")
  add_dependencies(centridem_tests centridem)
  include(GoogleTest)
  # Tests run side by side (ctest -j) on few cores: threads that spin at a barrier while their
  # partner waits for a core would slow the 2-thread tests many times over.
  gtest_discover_tests(centridem_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "OMP_WAIT_POLICY=passive")
  # The domain split under mpirun at 1, 2 and 4 processes (oversubscribed on small hosts),
  # one engine thread each. Under the sanitizers without leak detection: Open MPI's own
  # allocations outlive MPI_Finalize, many in components it has unloaded by then, which no
  # suppression can name.
  if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
    file(GLOB CENTRIDEM_MPI_TESTS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/mpi/*.cpp)
    add_executable(centridem_mpi_tests ${CENTRIDEM_MPI_TESTS})
    target_link_libraries(centridem_mpi_tests PRIVATE centridem_lib GTest::gtest)
    set(CENTRIDEM_MPI_TEST_ENV "OMP_NUM_THREADS=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
    if(CENTRIDEM_SANITIZE)
      list(APPEND CENTRIDEM_MPI_TEST_ENV "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
    endif()
    foreach(processes 1 2 4)
      add_test(NAME domain_split_P${processes}
               COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${processes} --oversubscribe ${MPIEXEC_PREFLAGS}
                       $<TARGET_FILE:centridem_mpi_tests> ${MPIEXEC_POSTFLAGS})
      set_tests_properties(domain_split_P${processes} PROPERTIES ENVIRONMENT "${CENTRIDEM_MPI_TEST_ENV}" TIMEOUT 600)
    endforeach()
  endif()
endif()

if(CENTRIDEM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB CENTRIDEM_BENCHES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
  foreach(src ${CENTRIDEM_BENCHES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE centridem_lib benchmark::benchmark)
  endforeach()
endif()

if(CENTRIDEM_FUZZ)
  # libFuzzer's coverage feedback from the parser itself; the rest of the library (and the
  # tests that share this build) stay free of its cost.
  set_source_files_properties(${CMAKE_SOURCE_DIR}/src/centridem/io/case.cpp PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
  file(GLOB CENTRIDEM_FUZZERS CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/fuzz/*.cpp)
  foreach(src ${CENTRIDEM_FUZZERS})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE centridem_lib)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
