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
if(OPTIVOL_SANITIZE)
  target_compile_options(optivol_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(optivol_flags INTERFACE -fsanitize=address,undefined)
endif()
