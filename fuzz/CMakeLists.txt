# libFuzzer targets, one per reader or parser of optivol's own
# (docs/reliability.md, "Fuzzing"; scripts/fuzz.sh builds and runs them).
set(OPTIVOL_FUZZ_TARGETS raw nrrd nifti metaimage gmsh opendx pfm tf tf2d lighting_tf slicer_preset camera scene cli)
if(OPTIVOL_HAVE_GDCM)
  list(APPEND OPTIVOL_FUZZ_TARGETS dicom)
endif()
foreach(t ${OPTIVOL_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE optivol_core optivol_flags)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
add_custom_target(fuzz_all)
list(TRANSFORM OPTIVOL_FUZZ_TARGETS PREPEND fuzz_ OUTPUT_VARIABLE OPTIVOL_FUZZ_EXES)
add_dependencies(fuzz_all ${OPTIVOL_FUZZ_EXES})
