# Warnings and code-generation flags for optivol's own targets.
add_library(optivol_flags INTERFACE)
target_compile_options(optivol_flags INTERFACE -Wall -Wextra -Wpedantic -Wno-missing-field-initializers)
# Fused multiply-add in the kernels (ISO mode would otherwise disable contraction).
target_compile_options(optivol_flags INTERFACE -ffp-contract=fast)
if(OPTIVOL_ARCH)
  # The machine's SIMD width (AVX2/AVX-512 here) through the compiler; set
  # OPTIVOL_ARCH="" for a portable build.
  target_compile_options(optivol_flags INTERFACE -march=${OPTIVOL_ARCH})
endif()
if(OPTIVOL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "OPTIVOL_FUZZ needs clang (libFuzzer): configure with the fuzz preset")
  endif()
  # Coverage for libFuzzer in every unit; the targets link the fuzzer's main.
  target_compile_options(optivol_flags INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined -gline-tables-only)
  target_link_options(optivol_flags INTERFACE -fsanitize=address,undefined)
endif()
if(OPTIVOL_TSAN)
  target_compile_options(optivol_flags INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(optivol_flags INTERFACE -fsanitize=thread)
endif()
if(OPTIVOL_SANITIZE)
  # UBSan's object-size check is off: it bounds accesses by
  # __builtin_object_size, the whole object, which ASan's redzones bound
  # already; with the kernels' pointer-overflow check (src/optivol) it was a
  # fifth of their compile (docs/design.md, "A lean CI build").
  target_compile_options(optivol_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
    -fno-sanitize=object-size)
  target_link_options(optivol_flags INTERFACE -fsanitize=address,undefined)
endif()
