# The test suite (CTest). C tests check the library against brute-force or independent
# references; Python tests (Debian's /usr/bin/python3 with numpy + h5py) drive the rsv tool
# and check its files with independent code. See tests/README.md.

set(PY /usr/bin/python3)
find_package(Threads REQUIRED)
set(FIXTURES ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
# the full real measurements, where the machine has them; without them the real-data tests
# run on the repository's crops in data/ (or fail under RSV_REQUIRE_DATA=1: tests/rsvtest.py)
set(SHARED_DATA ${PROJECT_SOURCE_DIR}/../shared/data)

add_test(NAME fixtures COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/make_fixtures.py ${FIXTURES})
set_tests_properties(fixtures PROPERTIES FIXTURES_SETUP loader_files)

function(rsv_c_test name)
  add_executable(${name} ${name}.c)
  target_link_libraries(${name} PRIVATE rsv_static Threads::Threads)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${HDF5_C_INCLUDE_DIRS})
  add_test(NAME ${name} COMMAND ${name} ${ARGN})
endfunction()

rsv_c_test(test_dataset)
rsv_c_test(test_stats)
rsv_c_test(test_suggest)
rsv_c_test(test_internal)
# ... and again on a file system without hard links or O_TMPFILE (tests/no_links.c); under
# ASan the shim is preloaded ahead of its runtime, which it tolerates when told
add_library(no_links MODULE no_links.c)
target_link_libraries(no_links PRIVATE ${CMAKE_DL_LIBS})
add_test(NAME test_internal_no_links COMMAND test_internal no-links)
set_tests_properties(test_internal_no_links PROPERTIES
  ENVIRONMENT "LD_PRELOAD=$<TARGET_FILE:no_links>"
  ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=string_append::verify_asan_link_order=0")
rsv_c_test(test_field)
rsv_c_test(test_render ${CMAKE_CURRENT_BINARY_DIR})
rsv_c_test(test_ray_lists)
# ... and on the portable candidate loops and tile code (src/render/lists/tile.c), which a CPU
# with AVX-512F never runs otherwise
add_test(NAME test_ray_lists_portable COMMAND test_ray_lists)
set_tests_properties(test_ray_lists_portable PROPERTIES ENVIRONMENT "RSV_NO_AVX512=1")
rsv_c_test(test_tf_lut)
rsv_c_test(test_gpu_scene)
target_sources(test_gpu_scene PRIVATE support/scene_host.c) # the GPU code run on the host
target_link_libraries(test_gpu_scene PRIVATE OpenMP::OpenMP_C)
rsv_c_test(test_server)
rsv_c_test(test_trace)
rsv_c_test(test_public_io)
set_tests_properties(test_server PROPERTIES TIMEOUT 180)
rsv_c_test(test_loaders ${FIXTURES})
set_tests_properties(test_loaders PROPERTIES FIXTURES_REQUIRED loader_files)

# The CUDA backend's host side over an emulation of the CUDA runtime (tests/gpu_mock): the
# library's objects with cuda.cu compiled as C++ instead of its backend, with or without
# nvcc. Only where the C++ compiler is the C compiler's kind (their sanitizer runtimes must
# match: make test-tsan names clang++), and not in the fuzz build.
include(CheckLanguage)
check_language(CXX)
if(CMAKE_CXX_COMPILER AND NOT RSV_FUZZ)
  enable_language(CXX)
endif()
if(CMAKE_CXX_COMPILER AND NOT RSV_FUZZ AND CMAKE_CXX_COMPILER_ID STREQUAL CMAKE_C_COMPILER_ID)
  add_library(rsv_gpu_mock STATIC $<TARGET_OBJECTS:rsv_objects> gpu_mock/cuda_mock.cpp)
  target_compile_options(rsv_gpu_mock PRIVATE -Wall -Wextra -Werror -ffp-contract=off -fno-exceptions -fno-rtti)
  target_include_directories(rsv_gpu_mock PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${HDF5_C_INCLUDE_DIRS})
  target_link_libraries(rsv_gpu_mock PUBLIC ${RSV_HOST_LINK_LIBS} ${CMAKE_DL_LIBS})
  add_executable(test_gpu_mock test_gpu_mock.c)
  target_link_libraries(test_gpu_mock PRIVATE rsv_gpu_mock Threads::Threads)
  target_include_directories(test_gpu_mock PRIVATE ${PROJECT_SOURCE_DIR}/src ${HDF5_C_INCLUDE_DIRS})
  add_test(NAME test_gpu_mock COMMAND test_gpu_mock)
  add_test(NAME test_gpu_mock_nodevice COMMAND test_gpu_mock nodevice)
  add_test(NAME test_gpu_mock_nodriver COMMAND test_gpu_mock nodriver)
  add_test(NAME test_gpu_mock_crosscheck COMMAND test_gpu_mock crosscheck)
  add_test(NAME test_gpu_mock_crosscheck_faulty COMMAND test_gpu_mock crosscheck faulty)
  # the viewer's handlers and sessions with the emulated GPU present (renders go to it);
  # the emulation prints each misuse of device memory as "cuda mock: ..."
  add_executable(test_server_gpu_mock test_server.c)
  target_link_libraries(test_server_gpu_mock PRIVATE rsv_gpu_mock Threads::Threads)
  add_test(NAME test_server_gpu_mock COMMAND test_server_gpu_mock)
  set_tests_properties(test_gpu_mock test_server_gpu_mock PROPERTIES FAIL_REGULAR_EXPRESSION "cuda mock:")
  set_tests_properties(test_server_gpu_mock PROPERTIES TIMEOUT 180)
endif()

# The CUDA backend was compiled into the library for the architectures we promise (issue #7:
# sm_80 and sm_90), checked from the library's own fat binary.
if(RSV_HAVE_CUDA)
  add_test(NAME cuda_build COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/check_fatbin.py $<TARGET_FILE:rsv_shared>)
endif()

# The public header must compile as plain C99 with pedantic warnings (as Embree checks).
add_executable(test_api_c99 test_api_c99.c)
set_target_properties(test_api_c99 PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
target_compile_options(test_api_c99 PRIVATE -pedantic)
target_link_libraries(test_api_c99 PRIVATE rsv_shared)
add_test(NAME test_api_c99 COMMAND test_api_c99)

if(RSV_SANITIZE OR RSV_TSAN)
  set(RSV_BUILD_FLAVOUR sanitized)
else()
  set(RSV_BUILD_FLAVOUR plain)
endif()
# Python tests get: rsv, the fixtures directory, ../shared/data, plain|sanitized.
function(rsv_py_test name)
  add_test(NAME ${name} COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.py $<TARGET_FILE:rsv>
           ${FIXTURES} ${SHARED_DATA} ${RSV_BUILD_FLAVOUR})
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77 ${ARGN})
endfunction()

# A shim that fills the disk for test_output_safety (LD_PRELOAD; a sanitizer's runtime must
# come first in a sanitized process, so only in plain builds)
if(NOT RSV_BUILD_FLAVOUR STREQUAL sanitized)
  add_library(fault_write SHARED fault_write.c)
  target_link_libraries(fault_write PRIVATE ${CMAKE_DL_LIBS})
  set(RSV_FAULT_ENV ENVIRONMENT RSV_FAULT_LIB=$<TARGET_FILE:fault_write>)
endif()

rsv_py_test(test_cli_errors FIXTURES_REQUIRED loader_files)
rsv_py_test(test_simulate)
rsv_py_test(test_info FIXTURES_REQUIRED loader_files)
rsv_py_test(test_probe)
rsv_py_test(test_real_data)
rsv_py_test(test_crops)
rsv_py_test(test_render_reference)
rsv_py_test(test_render_cli)
rsv_py_test(test_first_image)
rsv_py_test(test_view)
rsv_py_test(test_units)
rsv_py_test(test_columns)
rsv_py_test(test_figure)
rsv_py_test(test_exact_radius)
rsv_py_test(test_hostile ${RSV_FAULT_ENV})
rsv_py_test(test_tf_cap)
rsv_py_test(test_web_colormaps)

# The include layers (docs/architecture.md): no include from a lower layer into a higher one
# (scripts/check-includes.py, its table at the top); and the checker itself, on a copy of the
# tree with an upward include planted.
add_test(NAME include_layers COMMAND ${PY} ${PROJECT_SOURCE_DIR}/scripts/check-includes.py ${PROJECT_SOURCE_DIR})
add_test(NAME include_layers_planted COMMAND ${PY} ${CMAKE_CURRENT_SOURCE_DIR}/test_include_layers_planted.py
         ${PROJECT_SOURCE_DIR}/scripts/check-includes.py ${PROJECT_SOURCE_DIR})

# scripts/mutations.ini still matches the code (each mutation's text occurs once): the list
# of scripts/mutate.sh must move with the code it mutates.
add_test(NAME test_mutations_list COMMAND sh ${CMAKE_SOURCE_DIR}/scripts/mutate.sh --check)

# The viewer end to end in headless Chromium (needs tests/e2e/node_modules: make test
# installs playwright-core there with npm).
add_test(NAME test_viewer_e2e COMMAND sh -c "'${CMAKE_CURRENT_SOURCE_DIR}/e2e/run.sh' '$<TARGET_FILE:rsv>' '${CMAKE_CURRENT_BINARY_DIR}'")
set_tests_properties(test_viewer_e2e PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# The server under abuse (200 connections, slow clients, oversized and invalid requests,
# views racing with render cancellation), writers killed mid-file, and resource limits.
# Memory bounds and ulimit cases run in the plain build only (the 4th argument).
rsv_py_test(test_server_abuse TIMEOUT 300 RUN_SERIAL TRUE)
rsv_py_test(test_output_safety TIMEOUT 300 ${RSV_FAULT_ENV})
rsv_py_test(test_resource_limits TIMEOUT 600 RUN_SERIAL TRUE)

# Fuzz targets (tests/fuzz/, docs/reliability.md): every build replays each target's corpus
# through a plain main(); with -DRSV_FUZZ=ON (clang) the libFuzzer binaries are built too.
set(RSV_FUZZ_TARGETS text_samples config color batch server_json cli_options hdf5)
set(RSV_CLI_PARSERS ${PROJECT_SOURCE_DIR}/cli/options.c ${PROJECT_SOURCE_DIR}/cli/field_options.c
    ${PROJECT_SOURCE_DIR}/cli/render_options.c ${PROJECT_SOURCE_DIR}/cli/view_file.c)
foreach(t ${RSV_FUZZ_TARGETS})
  set(sources fuzz/fuzz_${t}.c)
  if(t STREQUAL "cli_options")
    list(APPEND sources ${RSV_CLI_PARSERS})
  endif()
  add_executable(replay_${t} ${sources} fuzz/replay_main.c)
  target_link_libraries(replay_${t} PRIVATE rsv_static PkgConfig::CJSON m)
  target_include_directories(replay_${t} PRIVATE ${HDF5_C_INCLUDE_DIRS})
  add_test(NAME fuzz_replay_${t} COMMAND replay_${t} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${t})
  if(RSV_FUZZ)
    add_executable(fuzz_${t} ${sources})
    target_link_libraries(fuzz_${t} PRIVATE rsv_static PkgConfig::CJSON m)
    target_include_directories(fuzz_${t} PRIVATE ${HDF5_C_INCLUDE_DIRS})
    target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()

# The Python package (python/): pytest over tests/python, the CLI's images to compare with. In
# the ASan build the extension is instrumented and the interpreter is not: the runtime is
# preloaded, and leak checking (of a whole interpreter) is left to the C tests.
if(RSV_HAVE_PYTHON AND NOT RSV_TSAN)
  set(RSV_PY_ENV "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "RSV_BIN=$<TARGET_FILE:rsv>"
      "RSV_SHARED_DATA=${SHARED_DATA}" "RSV_DATA=${PROJECT_SOURCE_DIR}/data" "PYTHONDONTWRITEBYTECODE=1"
      "RSV_BUILD_DIR=${CMAKE_BINARY_DIR}")
  if(RSV_SANITIZE)
    execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=libasan.so
                    OUTPUT_VARIABLE RSV_LIBASAN OUTPUT_STRIP_TRAILING_WHITESPACE)
    list(APPEND RSV_PY_ENV "LD_PRELOAD=${RSV_LIBASAN}" "ASAN_OPTIONS=detect_leaks=0" "RSV_SANITIZED=1")
  endif()
  add_test(NAME test_python COMMAND ${PY} -m pytest -q -p no:cacheprovider
           --basetemp=${CMAKE_CURRENT_BINARY_DIR}/pytest ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(test_python PROPERTIES ENVIRONMENT "${RSV_PY_ENV}" TIMEOUT 900)
  # the example of docs/python.md, run as a user runs it (xrayutilities, matplotlib)
  add_test(NAME python_example COMMAND ${PY} ${PROJECT_SOURCE_DIR}/examples/xrayutilities_scan.py
           --out ${CMAKE_CURRENT_BINARY_DIR}/python_example)
  set_tests_properties(python_example PROPERTIES ENVIRONMENT "${RSV_PY_ENV}" TIMEOUT 600)
endif()

# ThreadSanitizer: the libomp runtime is not annotated (tests/tsan.supp explains).
if(RSV_TSAN)
  find_library(RSV_ARCHER archer PATHS /usr/lib/llvm-14/lib /usr/lib/llvm-16/lib NO_DEFAULT_PATH)
  if(NOT RSV_ARCHER)
    message(FATAL_ERROR "RSV_TSAN needs LLVM's Archer (libarcher.so, Debian package libomp-14-dev)")
  endif()
  get_property(all_tests DIRECTORY PROPERTY TESTS)
  set_property(TEST ${all_tests} APPEND PROPERTY ENVIRONMENT
    "OMP_TOOL_LIBRARIES=${RSV_ARCHER}"
    "TSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp:halt_on_error=1:second_deadlock_stack=1")
endif()

# Under the sanitizers, library caches that live until exit are not leaks of ours.
if(RSV_SANITIZE)
  get_property(all_tests DIRECTORY PROPERTY TESTS)
  set_property(TEST ${all_tests} APPEND PROPERTY ENVIRONMENT
    "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0"
    "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
endif()
