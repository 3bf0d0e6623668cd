// The kernel instantiations of the grid renderer, one (scheme, classifier)
// pair each, split over several translation units so that they compile in
// parallel (render/grid_tiles_*.cpp define them; grid_renderer.cpp declares
// them extern and only dispatches). Each list is an X-macro: X(Scheme, Cls).
#pragma once

#include "optivol/integrate/any_scheme.h"
#include "optivol/render/chromatic_ea.h"
#include "optivol/render/grid_iso.h"
#include "optivol/render/grid_refraction.h"
#include "optivol/render/grid_tiles.h"

namespace optivol {

template <class T, Interpolation I>
using Post = PostClassifier<T, I>;
using PostU8Tri = Post<uint8_t, Interpolation::Trilinear>;
using PostU8Near = Post<uint8_t, Interpolation::Nearest>;
using PostI16Tri = Post<int16_t, Interpolation::Trilinear>;
using PostI16Near = Post<int16_t, Interpolation::Nearest>;
using PostU16Tri = Post<uint16_t, Interpolation::Trilinear>;
using PostU16Near = Post<uint16_t, Interpolation::Nearest>;
using PostF32Tri = Post<float, Interpolation::Trilinear>;
using PostF32Near = Post<float, Interpolation::Nearest>;
using PostF32BSpline = Post<float, Interpolation::BSpline>;
using PostF32CatmullRom = Post<float, Interpolation::CatmullRom>;
using PreTri = PreClassifier<Interpolation::Trilinear>;
using PreNear = PreClassifier<Interpolation::Nearest>;
using ShadedTri = ShadedClassifier<PostF32Tri>;
using ShadedNear = ShadedClassifier<PostF32Near>;
using ShadedBSpline = ShadedClassifier<PostF32BSpline>;
using ShadedCatmullRom = ShadedClassifier<PostF32CatmullRom>;
using PacketShadedF32 = PacketShadedClassifier<float>;
using PacketShadedU8 = PacketShadedClassifier<uint8_t>;
using PacketShadedI16 = PacketShadedClassifier<int16_t>;
using PacketShadedU16 = PacketShadedClassifier<uint16_t>;
using ChromaticTri = ChromaticClassifier<PostF32Tri>;
using ChromaticNear = ChromaticClassifier<PostF32Near>;
using ChromaticBSpline = ChromaticClassifier<PostF32BSpline>;
using ChromaticCatmullRom = ChromaticClassifier<PostF32CatmullRom>;
using RefractionAny = RefractionTracer<AnyScheme>;

}  // namespace optivol

// clang-format off
// One instance per classifier for the three grid schemes (integrate/any_scheme.h).
#define OPTIVOL_FOR_SCHEMES(X, C) X(AnyScheme, C)
// float32 post-classification, trilinear and nearest (the SIMD packet kernel).
#define OPTIVOL_GRID_TILES_FLOAT(X) \
  OPTIVOL_FOR_SCHEMES(X, PostF32Tri) \
  OPTIVOL_FOR_SCHEMES(X, PostF32Near)
// Integer post-classification and pre-classification.
#define OPTIVOL_GRID_TILES_INT(X) \
  OPTIVOL_FOR_SCHEMES(X, PostU8Tri) \
  OPTIVOL_FOR_SCHEMES(X, PostU8Near) \
  OPTIVOL_FOR_SCHEMES(X, PostI16Tri) \
  OPTIVOL_FOR_SCHEMES(X, PostI16Near) \
  OPTIVOL_FOR_SCHEMES(X, PostU16Tri) \
  OPTIVOL_FOR_SCHEMES(X, PostU16Near) \
  OPTIVOL_FOR_SCHEMES(X, PreTri) \
  OPTIVOL_FOR_SCHEMES(X, PreNear)
// Shading (scalar and packet), over four translation units (the shaded
// classifier is the heaviest to compile), and the cubic filters.
#define OPTIVOL_GRID_TILES_SHADED(X) \
  OPTIVOL_FOR_SCHEMES(X, ShadedTri) \
  OPTIVOL_FOR_SCHEMES(X, ShadedNear)
#define OPTIVOL_GRID_TILES_SHADED_BSPLINE(X) OPTIVOL_FOR_SCHEMES(X, ShadedBSpline)
#define OPTIVOL_GRID_TILES_SHADED_CATMULL_ROM(X) OPTIVOL_FOR_SCHEMES(X, ShadedCatmullRom)
#define OPTIVOL_GRID_TILES_PACKET_SHADED(X) \
  OPTIVOL_FOR_SCHEMES(X, PacketShadedF32) \
  OPTIVOL_FOR_SCHEMES(X, PacketShadedU8)
#define OPTIVOL_GRID_TILES_PACKET_SHADED_16(X) \
  OPTIVOL_FOR_SCHEMES(X, PacketShadedI16) \
  OPTIVOL_FOR_SCHEMES(X, PacketShadedU16)
#define OPTIVOL_GRID_TILES_CUBIC(X) \
  OPTIVOL_FOR_SCHEMES(X, PostF32BSpline) \
  OPTIVOL_FOR_SCHEMES(X, PostF32CatmullRom)
// Per-channel extinction (float32 samples, every reconstruction filter).
#define OPTIVOL_GRID_TILES_CHROMATIC(X) \
  OPTIVOL_FOR_SCHEMES(X, ChromaticTri) \
  OPTIVOL_FOR_SCHEMES(X, ChromaticNear) \
  OPTIVOL_FOR_SCHEMES(X, ChromaticBSpline) \
  OPTIVOL_FOR_SCHEMES(X, ChromaticCatmullRom)
// Whole-ray tracers: exact isosurfaces and refraction.
#define OPTIVOL_GRID_TILES_TRACE(X) \
  X(AnyScheme, IsoSurfaceTracer) \
  X(AnyScheme, RefractionAny)

#define OPTIVOL_GRID_TILES_EXTERN(S, C) \
  extern template uint64_t render_grid_tiles<S, C>(const C&, const GridJob&, Image&, Progress*);
#define OPTIVOL_GRID_TILES_DEFINE(S, C) \
  template uint64_t render_grid_tiles<S, C>(const C&, const GridJob&, Image&, Progress*);
// clang-format on
