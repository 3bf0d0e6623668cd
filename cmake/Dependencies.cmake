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

if(OPTIVOL_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(OPTIVOL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
