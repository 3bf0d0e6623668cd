# Dependency finding: one block per dependency. Required ones first, then the
# optional adapters (DESIGN.md §4): each sets OPTIVOL_HAVE_<X>.
find_package(Threads REQUIRED)
find_package(TBB REQUIRED)
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)

# OpenEXR (libopenexr-dev): EXR output.
set(OPTIVOL_HAVE_EXR OFF)
if(OPTIVOL_WITH_EXR)
  find_package(OpenEXR CONFIG QUIET)
  if(OpenEXR_FOUND)
    set(OPTIVOL_HAVE_EXR ON)
  else()
    message(STATUS "optivol: OpenEXR not found, EXR output disabled")
  endif()
endif()

# VTK 9 (libvtk9-dev): .vti and legacy .vtk readers.
set(OPTIVOL_HAVE_VTK OFF)
if(OPTIVOL_WITH_VTK)
  find_package(VTK QUIET COMPONENTS CommonCore CommonDataModel IOXML IOLegacy IOExodus IOParallelXML IOHDF IONetCDF
    ImagingCore FiltersCore)
  if(VTK_FOUND)
    set(OPTIVOL_HAVE_VTK ON)
  else()
    message(STATUS "optivol: VTK not found, .vti/.vtk readers disabled")
  endif()
endif()

# GDCM 3 (libgdcm-dev): DICOM series.
set(OPTIVOL_HAVE_GDCM OFF)
if(OPTIVOL_WITH_GDCM)
  find_package(GDCM CONFIG QUIET)
  if(GDCM_FOUND)
    set(OPTIVOL_HAVE_GDCM ON)
  else()
    message(STATUS "optivol: GDCM not found, DICOM reader disabled")
  endif()
endif()

# NanoVDB (libnanovdb-dev, headers only): the sparse medium and .nvdb files.
# OpenVDB (libopenvdb-dev) for .vdb files, through the find module it ships;
# that module needs Boost.Iostreams' CMake package (libboost-iostreams-dev,
# which libopenvdb-dev does not pull in), so it is looked for first.
set(OPTIVOL_HAVE_NANOVDB OFF)
set(OPTIVOL_HAVE_OPENVDB OFF)
if(OPTIVOL_WITH_VDB)
  find_path(NANOVDB_INCLUDE_DIR nanovdb/NanoVDB.h)
  if(NANOVDB_INCLUDE_DIR)
    set(OPTIVOL_HAVE_NANOVDB ON)
    find_path(OPENVDB_MODULE_DIR FindOpenVDB.cmake PATHS ${CMAKE_SYSTEM_PREFIX_PATH}
      PATH_SUFFIXES lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB lib/cmake/OpenVDB NO_DEFAULT_PATH)
    find_package(boost_iostreams CONFIG QUIET)
    if(OPENVDB_MODULE_DIR AND boost_iostreams_FOUND)
      list(APPEND CMAKE_MODULE_PATH ${OPENVDB_MODULE_DIR})
      find_package(OpenVDB QUIET)
      if(OpenVDB_FOUND)
        set(OPTIVOL_HAVE_OPENVDB ON)
      endif()
    endif()
    if(NOT OPTIVOL_HAVE_OPENVDB)
      message(STATUS "optivol: OpenVDB (with libboost-iostreams-dev) not found, .vdb reader disabled")
    endif()
  else()
    message(STATUS "optivol: NanoVDB not found, sparse volumes (.nvdb, .vdb) disabled")
  endif()
endif()

if(OPTIVOL_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(OPTIVOL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
