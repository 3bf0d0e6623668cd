include(GoogleTest)
set(OPTIVOL_TEST_DATA_DIR "${PROJECT_SOURCE_DIR}/data/cache" CACHE PATH "Real volumes fetched by scripts/fetch-data.sh")

function(optivol_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE optivol_core GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE OPTIVOL_TEST_DATA_DIR="${OPTIVOL_TEST_DATA_DIR}"
    OPTIVOL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" OPTIVOL_CLI="$<TARGET_FILE:optivol>")
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    DISCOVERY_TIMEOUT 60)
  # GoogleTest and the headers most tests include, parsed once per test
  # binary instead of once per file: parsing was most of a test file's
  # compile (docs/design.md, "A lean CI build").
  target_precompile_headers(${name} PRIVATE <gtest/gtest.h> <algorithm> <cmath> <fstream> <random> <string> <vector>
    "${CMAKE_CURRENT_SOURCE_DIR}/test_util.h" "${PROJECT_SOURCE_DIR}/include/optivol/error.h"
    "${PROJECT_SOURCE_DIR}/src/optivol/render/grid_renderer.h"
    "${PROJECT_SOURCE_DIR}/src/optivol/render/mesh_renderer.h")
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # Through the precompiled header GCC 12 reports the memcpy of
    # libstdc++'s own std::string operator+ (char_traits.h) as out of bounds,
    # as -Warray-bounds or as -Wstringop-overflow depending on the call, which
    # it keeps quiet as a system header's when the same header is included as
    # text (checked on dicom_test.cpp: no warning with cmake_pch.hxx included
    # without its .gch; the same report through a PCH:
    # github.com/canonical/mir/issues/2987). Both names of that one false
    # report are off in the tests.
    target_compile_options(${name} PRIVATE -Wno-array-bounds -Wno-stringop-overflow)
  endif()
  if(OPTIVOL_SANITIZE)
    # The tests' own units unoptimized in the ASan + UBSan build (the library
    # keeps -O1): their work is mostly in the library's calls, and -O0
    # compiles them in about 0.6x the time (docs/design.md, "A lean CI build").
    target_compile_options(${name} PRIVATE -O0)
  endif()
endfunction()

optivol_test(optivol_unit_tests unit
  math/exp_test.cpp field/grid_test.cpp field/tet_mesh_test.cpp traverse/grid_march_test.cpp integrate/schemes_test.cpp
  integrate/linear_test.cpp render/mesh_renderer_test.cpp light/shading_test.cpp light/reconstruction_test.cpp light/presence_test.cpp light/brdf_table_test.cpp light/npr_test.cpp light/environment_test.cpp light/refraction_test.cpp light/shade_lanes_test.cpp render/grid_iso_test.cpp render/mesh_shading_test.cpp render/mesh_surface_test.cpp render/mesh_refraction_test.cpp optics/tf_auto_test.cpp
  optics/transfer_function_test.cpp optics/paraview_presets_test.cpp optics/slicer_presets_test.cpp render/grid_renderer_test.cpp io/readers_test.cpp io/mesh_readers_test.cpp io/orientation_test.cpp io/vtk_formats_test.cpp
  scene/scene_test.cpp render/scattering_test.cpp render/slab_reference_test.cpp
  render/ea_film_test.cpp render/chromatic_ea_test.cpp render/placement_test.cpp render/coverage_test.cpp render/projection_test.cpp render/clip_test.cpp render/determinism_test.cpp integrate/tracking_test.cpp
  util/bulk_allocator_test.cpp render/mesh_batch_test.cpp traverse/tet_walk_test.cpp io/fuzz_inputs_test.cpp)
# The fuzz targets' code runs on their findings and corpora (io/fuzz_inputs_test.cpp).
target_include_directories(optivol_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/fuzz)
if(OPTIVOL_HAVE_GDCM)
  # The DICOM reader is an optional adapter: its tests join when it is built.
  target_sources(optivol_unit_tests PRIVATE io/dicom_test.cpp)
  set_source_files_properties(io/fuzz_inputs_test.cpp PROPERTIES COMPILE_DEFINITIONS OPTIVOL_TEST_HAVE_GDCM=1)
endif()
if(OPTIVOL_HAVE_OPENVDB)
  # The sparse medium's tests read OpenVDB files and write NanoVDB files
  # with NanoVDB's own builder and writer (zlib-compressed).
  target_sources(optivol_unit_tests PRIVATE render/vdb_test.cpp)
  set_source_files_properties(render/vdb_test.cpp PROPERTIES COMPILE_DEFINITIONS NANOVDB_USE_ZIP)
  target_link_libraries(optivol_unit_tests PRIVATE ZLIB::ZLIB)
endif()
# Rounds as the mesh renderer's sources do (src/optivol/CMakeLists.txt): the
# batched and one-by-one forms compared bit for bit.
set_source_files_properties(render/mesh_batch_test.cpp traverse/tet_walk_test.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off
  SKIP_PRECOMPILE_HEADERS ON)
if(OPTIVOL_SANITIZE)
  # Optimized (-O1, as the library) in the sanitizer build all the same: the
  # tests whose own code is much of their time (NanoVDB's grid builder,
  # references computed in the test, loops over the pixels) ran up to 3x
  # longer at -O0. Without the precompiled header, which is built at -O0.
  set_source_files_properties(render/vdb_test.cpp render/scattering_test.cpp render/mesh_renderer_test.cpp
    render/placement_test.cpp PROPERTIES COMPILE_OPTIONS -O1 SKIP_PRECOMPILE_HEADERS ON)
endif()
# The renderer's threaded paths under ThreadSanitizer (the tsan preset):
# tiles, the caches built on first use (gradients, masks, float copies,
# pre-classification, light volumes), progress, the pre-integration tables,
# the mesh set-up and projected tetrahedra's sort, the film's passes.
if(OPTIVOL_TSAN)
  optivol_test(optivol_tsan_tests tsan
    render/determinism_test.cpp render/grid_renderer_test.cpp render/mesh_renderer_test.cpp render/ea_film_test.cpp
    render/scattering_test.cpp render/clip_test.cpp render/projection_test.cpp render/coverage_test.cpp
    render/chromatic_ea_test.cpp render/mesh_batch_test.cpp render/placement_test.cpp light/shading_test.cpp
    light/presence_test.cpp light/environment_test.cpp integrate/schemes_test.cpp)
  set_source_files_properties(render/mesh_batch_test.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off SKIP_PRECOMPILE_HEADERS ON)
endif()
optivol_test(optivol_regression_tests image render/regression_test.cpp)
# Slow statistical cases (label "slow"): the release build runs them once; the
# sanitizer build runs the "unit" label only.
optivol_test(optivol_slow_tests slow render/slab_test.cpp)
optivol_test(optivol_cli_tests cli apps/cli_test.cpp)
add_dependencies(optivol_cli_tests optivol)
if(OPTIVOL_HAVE_EXR)
  # The EXR header is read back with OpenEXR itself.
  target_link_libraries(optivol_cli_tests PRIVATE OpenEXR::OpenEXR)
  target_compile_definitions(optivol_cli_tests PRIVATE OPTIVOL_TEST_HAVE_EXR=1)
endif()

if(OPTIVOL_HAVE_OPENVDB)
  target_compile_definitions(optivol_cli_tests PRIVATE OPTIVOL_TEST_HAVE_OPENVDB=1)
endif()
if(OPTIVOL_HAVE_GDCM)
  target_compile_definitions(optivol_cli_tests PRIVATE OPTIVOL_TEST_HAVE_GDCM=1)
endif()

add_custom_target(update-references
  COMMAND ${CMAKE_COMMAND} -E env OPTIVOL_UPDATE_REFERENCES=1 $<TARGET_FILE:optivol_regression_tests>
  DEPENDS optivol_regression_tests
  COMMENT "Regenerating the image regression references under tests/render/references")
