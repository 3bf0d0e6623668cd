# optivol_core: the library. Adapters are object libraries with their own
# include paths and flags whose objects join the core, plus a CMake-generated
# registration list, so no #ifdef is needed anywhere.
# The parallel layer: TBB, or plain threads for ThreadSanitizer (the tsan
# preset; backend/cpu/parallel_threads.cpp says why).
if(OPTIVOL_PARALLEL STREQUAL "threads")
  set(OPTIVOL_PARALLEL_SOURCE backend/cpu/parallel_threads.cpp)
elseif(OPTIVOL_PARALLEL STREQUAL "tbb")
  set(OPTIVOL_PARALLEL_SOURCE backend/cpu/parallel.cpp)
else()
  message(FATAL_ERROR "OPTIVOL_PARALLEL must be tbb or threads, not '${OPTIVOL_PARALLEL}'")
endif()

# The readers and parsers and what they need: all that the fuzz targets
# (fuzz/) link, so that the fuzz build compiles no renderer.
set(OPTIVOL_PARSE_SOURCES
  util/error.cpp util/bulk_allocator.cpp util/mapped_file.cpp util/atomic_file.cpp util/progress.cpp util/interrupt.cpp
  field/volume.cpp field/tet_mesh.cpp field/tetrahedralize.cpp
  optics/transfer_function.cpp optics/color_space.cpp optics/transfer_function_2d.cpp
  render/camera.cpp render/render_options.cpp render/render_params.cpp
  light/lights.cpp light/shading_options.cpp light/env_map.cpp light/environment.cpp optics/brdf_table.cpp
  ${OPTIVOL_PARALLEL_SOURCE} util/params.cpp scene/params.cpp scene/scene.cpp
  io/formats.cpp io/header_text.cpp io/payload.cpp io/raw_sidecar.cpp io/nrrd.cpp io/nifti.cpp io/metaimage.cpp io/opendx.cpp io/gmsh.cpp
  io/image_io.cpp)
set(OPTIVOL_ADAPTER_DECLS "")
set(OPTIVOL_ADAPTER_CALLS "")
macro(optivol_adapter name)
  string(APPEND OPTIVOL_ADAPTER_DECLS "void register_${name}_formats(FormatRegistry& r);\n")
  string(APPEND OPTIVOL_ADAPTER_CALLS "  register_${name}_formats(r);\n")
endmacro()
# The DICOM adapter (GDCM), in the full library and in the fuzz build (its
# series assembly is optivol's; GDCM parses the files).
macro(optivol_dicom_adapter)
  add_library(optivol_dicom OBJECT io/dicom/dicom_reader.cpp io/dicom/dicom_framing.cpp io/dicom/worker_process.cpp)
  target_include_directories(optivol_dicom PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src
    ${GDCM_INCLUDE_DIRS})
  target_link_libraries(optivol_dicom PRIVATE optivol_flags gdcmMSFF ZLIB::ZLIB)
  target_sources(optivol_core PRIVATE $<TARGET_OBJECTS:optivol_dicom>)
  target_link_libraries(optivol_core PRIVATE gdcmMSFF)
  optivol_adapter(dicom)
endmacro()

if(OPTIVOL_FUZZ)
  add_library(optivol_core STATIC ${OPTIVOL_PARSE_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/adapters.cpp)
  target_include_directories(optivol_core PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(optivol_core PUBLIC optivol_flags TBB::tbb Threads::Threads nlohmann_json::nlohmann_json
    PRIVATE ZLIB::ZLIB PNG::PNG)
  if(OPTIVOL_HAVE_GDCM)
    optivol_dicom_adapter()
  endif()
  configure_file(io/adapters.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/adapters.cpp @ONLY)
  return()
endif()

# The render kernels' units: templates instantiated per sample type, scheme,
# shading and filter, hundreds of inlined loads each.
set(OPTIVOL_KERNEL_SOURCES render/grid_renderer.cpp render/grid_tiles_float.cpp render/grid_tiles_int.cpp
  render/grid_tiles_shaded.cpp render/grid_tiles_shaded_bspline.cpp render/grid_tiles_shaded_catmull_rom.cpp
  render/grid_tiles_packet_shaded.cpp render/grid_tiles_packet_shaded_16.cpp render/grid_tiles_cubic.cpp
  render/grid_tiles_trace.cpp render/grid_tiles_chromatic.cpp render/grid_scattering.cpp render/mesh_renderer.cpp)
add_library(optivol_core STATIC ${OPTIVOL_PARSE_SOURCES} ${OPTIVOL_KERNEL_SOURCES}
  optics/tf_auto.cpp
  render/pick.cpp render/mesh_fields.cpp render/projected_tetrahedra.cpp integrate/preintegration.cpp
  render/film.cpp render/grid_fields.cpp render/scattering_render.cpp render/mesh_scattering.cpp render/projection.cpp
  traverse/bvh.cpp light/light_volume.cpp)
# The mesh walk's edge products must round identically wherever they are
# computed (traverse/tet_walk.h): no fused multiply-adds chosen per call site.
set_source_files_properties(render/mesh_renderer.cpp render/mesh_fields.cpp render/projected_tetrahedra.cpp render/mesh_scattering.cpp PROPERTIES COMPILE_OPTIONS
  -ffp-contract=off)
# The sanitizer build compiles the kernels without use-after-scope poisoning
# of their stack, which cost a third of their compile under ASan + UBSan, and
# without UBSan's pointer-overflow check (their pointers are a base plus an
# int32 index, whose arithmetic signed-integer-overflow checks, and ASan
# checks every load); every other check stays, and the readers, parsers,
# CLI and tests keep both (docs/design.md, "A lean CI build"). Appended
# after the line above, which sets the mesh units' options.
set(OPTIVOL_KERNEL_SANITIZE_OPTIONS -fno-sanitize-address-use-after-scope -fno-sanitize=pointer-overflow)
if(OPTIVOL_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_property(SOURCE ${OPTIVOL_KERNEL_SOURCES} APPEND PROPERTY COMPILE_OPTIONS ${OPTIVOL_KERNEL_SANITIZE_OPTIONS})
endif()
target_include_directories(optivol_core PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(optivol_core PUBLIC optivol_flags TBB::tbb Threads::Threads nlohmann_json::nlohmann_json
  PRIVATE ZLIB::ZLIB PNG::PNG)


if(OPTIVOL_HAVE_EXR)
  add_library(optivol_exr OBJECT io/exr/exr_writer.cpp)
  target_include_directories(optivol_exr PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(optivol_exr PRIVATE optivol_flags OpenEXR::OpenEXR)
  target_sources(optivol_core PRIVATE $<TARGET_OBJECTS:optivol_exr>)
  target_link_libraries(optivol_core PRIVATE OpenEXR::OpenEXR)
  optivol_adapter(exr)
endif()

if(OPTIVOL_HAVE_VTK)
  add_library(optivol_vtk OBJECT io/vtk/vtk_image_reader.cpp io/vtk/vtk_mesh_reader.cpp)
  target_include_directories(optivol_vtk PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(optivol_vtk PRIVATE optivol_flags ${VTK_LIBRARIES})
  target_sources(optivol_core PRIVATE $<TARGET_OBJECTS:optivol_vtk>)
  target_link_libraries(optivol_core PRIVATE ${VTK_LIBRARIES})
  optivol_adapter(vtk)
  optivol_adapter(vtk_mesh)
endif()

if(OPTIVOL_HAVE_GDCM)
  optivol_dicom_adapter()
endif()

if(OPTIVOL_HAVE_NANOVDB)
  # NanoVDB's file reader inflates zlib-compressed grids with NANOVDB_USE_ZIP.
  set(OPTIVOL_VDB_SOURCES io/vdb/vdb_volume.cpp io/vdb/vdb_renderer.cpp io/vdb/nanovdb_reader.cpp)
  if(OPTIVOL_HAVE_OPENVDB)
    list(APPEND OPTIVOL_VDB_SOURCES io/vdb/openvdb_reader.cpp)
  endif()
  add_library(optivol_vdb OBJECT ${OPTIVOL_VDB_SOURCES})
  target_include_directories(optivol_vdb PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
  target_include_directories(optivol_vdb SYSTEM PRIVATE ${NANOVDB_INCLUDE_DIR})
  target_compile_definitions(optivol_vdb PRIVATE NANOVDB_USE_ZIP)
  if(OPTIVOL_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    # A render kernel too (OPTIVOL_KERNEL_SOURCES above).
    set_property(SOURCE io/vdb/vdb_renderer.cpp APPEND PROPERTY COMPILE_OPTIONS ${OPTIVOL_KERNEL_SANITIZE_OPTIONS})
  endif()
  target_link_libraries(optivol_vdb PRIVATE optivol_flags ZLIB::ZLIB TBB::tbb nlohmann_json::nlohmann_json)
  target_sources(optivol_core PRIVATE $<TARGET_OBJECTS:optivol_vdb>)
  optivol_adapter(nanovdb)
  if(OPTIVOL_HAVE_OPENVDB)
    target_link_libraries(optivol_vdb PRIVATE OpenVDB::openvdb)
    target_link_libraries(optivol_core PRIVATE OpenVDB::openvdb)
    optivol_adapter(openvdb)
  endif()
endif()

configure_file(io/adapters.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/adapters.cpp @ONLY)
target_sources(optivol_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/adapters.cpp)
