cmake_minimum_required(VERSION 3.25)
project(rsv VERSION 0.3.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS ON) # POSIX + GNU extensions (strcasecmp, M_PI, mkstemp)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_C_FLAGS_RELEASE "-O3 -DNDEBUG")

option(RSV_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(RSV_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; implies the sanitizers)" OFF)
option(RSV_TSAN "Build with ThreadSanitizer" OFF)

# Messages are bounded on purpose: snprintf truncation of long paths is intended.
add_compile_options($<$<COMPILE_LANGUAGE:C>:-Wall> $<$<COMPILE_LANGUAGE:C>:-Wextra> $<$<COMPILE_LANGUAGE:C>:-Werror>)
if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
  add_compile_options($<$<COMPILE_LANGUAGE:C>:-Wno-format-truncation>)
endif()
# No fused multiply-adds behind the code's back: the AVX-512 candidate loop (run-time
# dispatch, src/interp) must give the very sums of the portable one, as the GPU's -fmad=false does.
add_compile_options($<$<COMPILE_LANGUAGE:C>:-ffp-contract=off>)
# __FILE__ (in error messages) relative to the project, whatever the checkout's path (gcc and
# clang; the CUDA emulation's C++ build too)
add_compile_options($<$<OR:$<COMPILE_LANGUAGE:C>,$<COMPILE_LANGUAGE:CXX>>:-fmacro-prefix-map=${PROJECT_SOURCE_DIR}/=>)
add_compile_options($<$<COMPILE_LANGUAGE:CUDA>:-Xcompiler=-fmacro-prefix-map=${PROJECT_SOURCE_DIR}/=>)
if(RSV_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RSV_FUZZ needs clang: cmake -DCMAKE_C_COMPILER=clang")
  endif()
  set(RSV_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(RSV_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(RSV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# ---- the CUDA backend (src/gpu): built when nvcc is found (CUDA 12+ at /usr/local/cuda, or
# CMAKE_CUDA_COMPILER); RSV_CUDA=OFF leaves it out, RSV_CUDA=ON insists. The sanitizer and
# fuzz builds leave it out: they test the C code, which includes the GPU's per-pixel code.
set(RSV_CUDA AUTO CACHE STRING "Build the CUDA backend: AUTO, ON or OFF")
set(RSV_NO_CUDA_REASON "it was configured with RSV_CUDA=OFF")
if(RSV_SANITIZE OR RSV_TSAN OR RSV_FUZZ)
  set(RSV_CUDA OFF)
  set(RSV_NO_CUDA_REASON "sanitizer and fuzz builds leave it out")
endif()
set(RSV_HAVE_CUDA OFF)
if(NOT RSV_CUDA STREQUAL "OFF")
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 80 90) # A100, H100 / H200 (each with its PTX for later cards)
    endif()
    enable_language(CUDA)
    find_package(CUDAToolkit REQUIRED)
    set(RSV_HAVE_CUDA ON)
  elseif(RSV_CUDA STREQUAL "ON")
    message(FATAL_ERROR "RSV_CUDA=ON but no CUDA compiler (nvcc) was found")
  else()
    set(RSV_NO_CUDA_REASON "nvcc was not found when it was built")
  endif()
endif()
message(STATUS "RSV CUDA backend: ${RSV_HAVE_CUDA}")

find_package(HDF5 REQUIRED COMPONENTS C)
find_package(OpenMP REQUIRED COMPONENTS C)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)
find_package(Threads REQUIRED)
find_package(PNG REQUIRED)

# ---- the library: one object build, static and shared from it ----------------------------
set(RSV_SOURCES
  src/core/status.c
  src/core/big_alloc.c
  src/core/select.c
  src/io/dataset.c
  src/io/dataset_append.c
  src/io/dataset_load.c
  src/io/load_options.c
  src/io/load_hdf5.c
  src/io/load_hdf5_objects.c
  src/io/load_hdf5_open.c
  src/io/load_hdf5_rows.c
  src/io/load_hdf5_read.c
  src/io/load_text.c
  src/io/columns.c
  src/io/hdf5_util.c
  src/io/hdf5_probe.c
  src/io/atomic_file.c
  src/io/config.c
  src/index/cell_grid.c
  src/index/cell_sort.c
  src/index/index.c
  src/index/knn.c
  src/interp/interp.c
  src/interp/kriging.c
  src/interp/field.c
  src/interp/names.c
  src/interp/grid.c
  src/interp/grid_write.c
  src/filter/median.c
  src/render/colormap.c
  src/render/colormap_tables.c
  src/render/png.c
  src/render/annotate.c
  src/render/slice.c
  src/render/profile.c
  src/render/tf.c
  src/render/renderer.c
  src/render/march.c
  src/render/trace.c
  src/render/device_check.c
  src/render/ray_mask.c
  src/render/lists/lists.c
  src/render/lists/choose.c
  src/render/lists/bin.c
  src/render/lists/tile.c
  src/render/lists/tile_avx512.c
  src/render/tf_lut.c
  src/render/view_json.c
  src/render/macrocells.c
  src/render/annotate_render.c
  src/render/annotate_box.c
  src/render/camera_path.c
  src/render/movie.c
  src/render/gpu_scene.c
  src/gpu/device_field.c
  src/server/http.c
  src/server/guard.c
  src/server/respond.c
  src/server/request.c
  src/server/routes.c
  src/server/handlers_data.c
  src/server/handlers_lattice.c
  src/server/handlers_view.c
  src/server/handlers_settings.c
  src/server/sessions.c
  ${CMAKE_BINARY_DIR}/static_files.c
  src/analysis/stats.c
  src/analysis/spacing.c
  src/analysis/suggest.c
  src/analysis/choose.c
  src/analysis/info_json.c
  src/analysis/roi.c
  src/analysis/hkl.c
  src/sim/presets.c
  src/sim/models.c
  src/sim/simulator.c
  src/sim/write_nexus.c
)
# The viewer's page (web/) embedded in the library at build time.
file(GLOB RSV_WEB_FILES ${PROJECT_SOURCE_DIR}/web/*)
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/static_files.c
  COMMAND ${CMAKE_COMMAND} -DWEB=${PROJECT_SOURCE_DIR}/web -DOUT=${CMAKE_BINARY_DIR}/static_files.c
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_web.cmake
  DEPENDS ${RSV_WEB_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_web.cmake
  COMMENT "Embedding web/")

# Everything but the GPU backend, which is its own object library: the CUDA one (cuda.cu)
# or gpu_none.c; the tests also link the objects with a host emulation of the CUDA one
# (tests/gpu_mock).
add_library(rsv_objects OBJECT ${RSV_SOURCES})
# glibc's vector math (libmvec) for kriging's exponentials, where the CPU is x86-64
include(CheckLibraryExists)
check_library_exists(mvec _ZGVbN2v_exp "" RSV_HAVE_LIBMVEC)
if(RSV_HAVE_LIBMVEC AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_compile_definitions(rsv_objects PRIVATE RSV_HAVE_LIBMVEC=1)
  set(RSV_MVEC mvec)
endif()
# kriging's exponents: sqrt without errno (never read), so that the loop vectorises
set_source_files_properties(src/interp/kriging.c PROPERTIES COMPILE_OPTIONS -fno-math-errno)
if(RSV_HAVE_CUDA)
  add_library(rsv_gpu_backend OBJECT src/gpu/cuda.cu)
  # every warning an error, as for the C code; the scene's functions are checked by both
  # -fmad=false: no fused multiply-adds, so that the exact test, the skipping lattice and the
  # compositing round as on the CPU (the GPU's images then match the CPU's to the byte but
  # for libdevice's log/exp/pow, a few ulp apart)
  target_compile_options(rsv_gpu_backend PRIVATE -Werror=all-warnings -Xcompiler=-Wall,-Wextra -fmad=false)
else()
  add_library(rsv_gpu_backend OBJECT src/gpu/gpu_none.c)
  target_compile_definitions(rsv_gpu_backend PRIVATE "RSV_NO_CUDA_REASON=\"${RSV_NO_CUDA_REASON}\"")
endif()
foreach(t rsv_objects rsv_gpu_backend)
  set_target_properties(${t} PROPERTIES POSITION_INDEPENDENT_CODE ON C_VISIBILITY_PRESET hidden
                        CUDA_VISIBILITY_PRESET hidden)
  target_compile_definitions(${t} PRIVATE RSV_BUILDING_LIBRARY ${HDF5_C_DEFINITIONS})
  target_include_directories(${t} PUBLIC include PRIVATE ${HDF5_C_INCLUDE_DIRS} ${PROJECT_SOURCE_DIR}/src/server)
endforeach()
target_link_libraries(rsv_objects PUBLIC OpenMP::OpenMP_C PkgConfig::CAIRO PkgConfig::MHD PkgConfig::CJSON PNG::PNG Threads::Threads)
set(RSV_OBJECT_FILES $<TARGET_OBJECTS:rsv_objects> $<TARGET_OBJECTS:rsv_gpu_backend>)

set(RSV_LINK_LIBS ${HDF5_C_LIBRARIES} PkgConfig::CAIRO PkgConfig::MHD PkgConfig::CJSON PNG::PNG Threads::Threads OpenMP::OpenMP_C ${RSV_MVEC} m)
set(RSV_HOST_LINK_LIBS ${RSV_LINK_LIBS}) # (for the tests' emulated GPU: no CUDA runtime)
if(RSV_HAVE_CUDA)
  # the static runtime: librsv needs no libcudart at run time, and finds the driver itself
  list(APPEND RSV_LINK_LIBS CUDA::cudart_static)
  target_link_libraries(rsv_gpu_backend PUBLIC CUDA::cudart_static)
endif()

add_library(rsv_static STATIC ${RSV_OBJECT_FILES})
set_target_properties(rsv_static PROPERTIES OUTPUT_NAME rsv)
target_include_directories(rsv_static PUBLIC include)
target_link_libraries(rsv_static PUBLIC ${RSV_LINK_LIBS})

add_library(rsv_shared SHARED ${RSV_OBJECT_FILES})
set_target_properties(rsv_shared PROPERTIES OUTPUT_NAME rsv VERSION ${PROJECT_VERSION} SOVERSION 0)
target_include_directories(rsv_shared PUBLIC include)
target_link_libraries(rsv_shared PRIVATE ${RSV_LINK_LIBS})

# ---- the command-line tool: public API only (links the shared library) ---------------------
add_executable(rsv
  cli/main.c
  cli/options.c
  cli/cmd_info.c
  cli/cmd_simulate.c
  cli/cmd_probe.c
  cli/cmd_slice.c
  cli/cmd_grid.c
  cli/cmd_profile.c
  cli/hkl_options.c
  cli/cmd_roi.c
  cli/field_options.c
  cli/render_options.c
  cli/view_file.c
  cli/cmd_render.c
  cli/cmd_movie.c
  cli/cmd_serve.c
)
target_include_directories(rsv PRIVATE cli)
target_link_libraries(rsv PRIVATE rsv_shared PkgConfig::CJSON m)
set_target_properties(rsv PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# ---- the Python package (python/): `import rsv` with build/python on PYTHONPATH -----------
# A CPython extension over the numpy C API (docs/python.md says why not cffi), linked with the
# static library: the package needs no librsv.so at run time. Built when Debian's python3-dev
# and python3-numpy are there (scripts/install-deps.sh installs them); RSV_PYTHON=OFF leaves
# it out.
option(RSV_PYTHON "Build the Python package (python/)" ON)
if(RSV_PYTHON)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the package is built for")
  find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
endif()
if(RSV_PYTHON AND Python3_Development.Module_FOUND AND Python3_NumPy_FOUND)
  set(RSV_PY_DIR ${CMAKE_BINARY_DIR}/python/rsv)
  Python3_add_library(rsv_python MODULE WITH_SOABI
    python/src/module.c python/src/samples.c python/src/settings.c python/src/scene.c)
  set_target_properties(rsv_python PROPERTIES OUTPUT_NAME _rsv LIBRARY_OUTPUT_DIRECTORY ${RSV_PY_DIR}
                        C_VISIBILITY_PRESET hidden)
  target_include_directories(rsv_python PRIVATE python/src)
  target_link_libraries(rsv_python PRIVATE rsv_static Python3::NumPy)
  # the pure-Python part, copied beside the extension whenever it changes
  file(GLOB RSV_PY_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/rsv/*.py)
  set(RSV_PY_COPIES)
  foreach(f ${RSV_PY_FILES})
    get_filename_component(n ${f} NAME)
    add_custom_command(OUTPUT ${RSV_PY_DIR}/${n} COMMAND ${CMAKE_COMMAND} -E copy ${f} ${RSV_PY_DIR}/${n}
                       DEPENDS ${f})
    list(APPEND RSV_PY_COPIES ${RSV_PY_DIR}/${n})
  endforeach()
  add_custom_target(rsv_python_files ALL DEPENDS ${RSV_PY_COPIES})
  add_dependencies(rsv_python rsv_python_files)
  # make install: the package where Debian's /usr/bin/python3 looks (/usr/local/lib/python3.X/dist-packages)
  # (Debian's python3 reads PREFIX/lib/python3.X/dist-packages for PREFIX /usr/local)
  set(RSV_PY_INSTALL_DIR
      lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages) # under the prefix
  install(TARGETS rsv_python LIBRARY DESTINATION ${RSV_PY_INSTALL_DIR}/rsv)
  install(FILES ${RSV_PY_FILES} DESTINATION ${RSV_PY_INSTALL_DIR}/rsv)
  set(RSV_HAVE_PYTHON ON)
  message(STATUS "RSV Python package: ${RSV_PY_DIR} (installs to PREFIX/${RSV_PY_INSTALL_DIR}/rsv)")
else()
  set(RSV_HAVE_PYTHON OFF)
  message(STATUS "RSV Python package: not built (python3-dev and python3-numpy are needed)")
endif()

# ---- make install: the tool, the library and its header --------------------------------------
include(GNUInstallDirs)
install(TARGETS rsv RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS rsv_shared rsv_static LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(FILES include/rsv.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# ---- tests ----------------------------------------------------------------------------------
enable_testing()
add_subdirectory(tests)

# ---- benchmarks (not tests: they print numbers, see bench/RESULTS.md) -------------------------
add_executable(bench_neighbours bench/bench_neighbours.c)
target_link_libraries(bench_neighbours PRIVATE rsv_shared m)
add_executable(bench_suggest bench/bench_suggest.c)
target_link_libraries(bench_suggest PRIVATE rsv_shared m)
add_executable(png_compare bench/png_compare.c)
target_link_libraries(png_compare PRIVATE PNG::PNG m)

