// The rendering modes of RenderOptions as enums, each with its names in one
// table (ModeNames<E>): the scene loader and the CLI decode a name once, at
// load, into a Mode<E>; the renderers switch on the enum and never parse a
// string per frame. The same tables give `optivol help` its choices.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "optivol/error.h"

namespace optivol {

enum class EstimatorKind : uint8_t { Emission, Path, Single, Mip, Minip, Average };
// The projections (render/projection.h), which show one value per ray.
inline bool is_projection(EstimatorKind k) {
  return k == EstimatorKind::Mip || k == EstimatorKind::Minip || k == EstimatorKind::Average;
}
// Grids: riemann | exact | taylor; meshes: constant | linear | preintegrated |
// gauss | riemann | exact; auto: the data's default (exact; linear, or gauss
// for the sampled models).
enum class SchemeChoice : uint8_t { Auto, Riemann, Exact, Taylor, Constant, Linear, Preintegrated, Gauss };
enum class Interpolation : uint8_t { Trilinear, Nearest, BSpline, CatmullRom };
enum class Classification : uint8_t { Post, Pre };
enum class Order : uint8_t { FrontToBack, BackToFront };
// Surface models and the phase functions of local shading (survey §3).
enum class ShadingChoice : uint8_t {
  None,
  Lambert,
  Phong,
  BlinnPhong,
  CookTorrance,
  BrdfTable,
  Gooch,
  Vicinity,
  Isotropic,
  HenyeyGreenstein,
  Schlick,
  Rayleigh,
  LambertSphere
};
// Grids: central .. bspline; meshes: cell | vertex; auto: central, cell.
enum class GradientChoice : uint8_t { Auto, Central, Forward, Sobel, ZuckerHummel, Regression, BSpline, Cell, Vertex };
enum class GradientStorage : uint8_t { Auto, Precomputed, OnTheFly, Half, Compact };
enum class Microfacet : uint8_t { GGX, Beckmann };
enum class PresenceKind : uint8_t { None, Iso, Boundary, Contour };
enum class MeshMethod : uint8_t { Raycast, Projected };
enum class RefractionMode : uint8_t { None, Continuous, Snell };
enum class PhaseKind : uint8_t { Isotropic, HenyeyGreenstein, Schlick, Rayleigh, LambertSphere, DoubleHG };
enum class LightSampling : uint8_t { Mis, Nee, Phase };

template <class E>
struct ModeNames;
#define OPTIVOL_MODE_NAMES(E, KEY, ...)                               \
  template <>                                                         \
  struct ModeNames<E> {                                               \
    static constexpr const char* key = KEY;                           \
    static constexpr std::pair<const char*, E> table[] = __VA_ARGS__; \
  };
OPTIVOL_MODE_NAMES(EstimatorKind, "estimator",
                   {{"emission", EstimatorKind::Emission},
                    {"path", EstimatorKind::Path},
                    {"single", EstimatorKind::Single},
                    {"mip", EstimatorKind::Mip},
                    {"minip", EstimatorKind::Minip},
                    {"average", EstimatorKind::Average}})
OPTIVOL_MODE_NAMES(SchemeChoice, "scheme",
                   {{"auto", SchemeChoice::Auto},
                    {"riemann", SchemeChoice::Riemann},
                    {"exact", SchemeChoice::Exact},
                    {"taylor", SchemeChoice::Taylor},
                    {"constant", SchemeChoice::Constant},
                    {"linear", SchemeChoice::Linear},
                    {"preintegrated", SchemeChoice::Preintegrated},
                    {"gauss", SchemeChoice::Gauss}})
OPTIVOL_MODE_NAMES(Interpolation, "interpolation",
                   {{"trilinear", Interpolation::Trilinear},
                    {"nearest", Interpolation::Nearest},
                    {"bspline", Interpolation::BSpline},
                    {"catmull-rom", Interpolation::CatmullRom}})
OPTIVOL_MODE_NAMES(Classification, "classify", {{"post", Classification::Post}, {"pre", Classification::Pre}})
OPTIVOL_MODE_NAMES(Order, "order", {{"front-to-back", Order::FrontToBack}, {"back-to-front", Order::BackToFront}})
OPTIVOL_MODE_NAMES(ShadingChoice, "shading",
                   {{"none", ShadingChoice::None},
                    {"lambert", ShadingChoice::Lambert},
                    {"phong", ShadingChoice::Phong},
                    {"blinn-phong", ShadingChoice::BlinnPhong},
                    {"cook-torrance", ShadingChoice::CookTorrance},
                    {"brdf-table", ShadingChoice::BrdfTable},
                    {"gooch", ShadingChoice::Gooch},
                    {"vicinity", ShadingChoice::Vicinity},
                    {"isotropic", ShadingChoice::Isotropic},
                    {"hg", ShadingChoice::HenyeyGreenstein},
                    {"schlick", ShadingChoice::Schlick},
                    {"rayleigh", ShadingChoice::Rayleigh},
                    {"lambert-sphere", ShadingChoice::LambertSphere}})
OPTIVOL_MODE_NAMES(GradientChoice, "gradient",
                   {{"auto", GradientChoice::Auto},
                    {"central", GradientChoice::Central},
                    {"forward", GradientChoice::Forward},
                    {"sobel", GradientChoice::Sobel},
                    {"zucker-hummel", GradientChoice::ZuckerHummel},
                    {"regression", GradientChoice::Regression},
                    {"bspline", GradientChoice::BSpline},
                    {"cell", GradientChoice::Cell},
                    {"vertex", GradientChoice::Vertex}})
OPTIVOL_MODE_NAMES(GradientStorage, "gradient_storage",
                   {{"auto", GradientStorage::Auto},
                    {"precomputed", GradientStorage::Precomputed},
                    {"on-the-fly", GradientStorage::OnTheFly},
                    {"half", GradientStorage::Half},
                    {"compact", GradientStorage::Compact}})
OPTIVOL_MODE_NAMES(Microfacet, "microfacet", {{"ggx", Microfacet::GGX}, {"beckmann", Microfacet::Beckmann}})
OPTIVOL_MODE_NAMES(PresenceKind, "presence",
                   {{"none", PresenceKind::None},
                    {"iso", PresenceKind::Iso},
                    {"boundary", PresenceKind::Boundary},
                    {"contour", PresenceKind::Contour}})
OPTIVOL_MODE_NAMES(MeshMethod, "method", {{"raycast", MeshMethod::Raycast}, {"projected", MeshMethod::Projected}})
OPTIVOL_MODE_NAMES(RefractionMode, "refraction",
                   {{"none", RefractionMode::None},
                    {"continuous", RefractionMode::Continuous},
                    {"snell", RefractionMode::Snell}})
OPTIVOL_MODE_NAMES(PhaseKind, "phase",
                   {{"isotropic", PhaseKind::Isotropic},
                    {"hg", PhaseKind::HenyeyGreenstein},
                    {"schlick", PhaseKind::Schlick},
                    {"rayleigh", PhaseKind::Rayleigh},
                    {"lambert-sphere", PhaseKind::LambertSphere},
                    {"double-hg", PhaseKind::DoubleHG}})
OPTIVOL_MODE_NAMES(LightSampling, "light_sampling",
                   {{"mis", LightSampling::Mis}, {"nee", LightSampling::Nee}, {"phase", LightSampling::Phase}})
#undef OPTIVOL_MODE_NAMES

// A mode: an enum value, set from the enum or decoded from its name (an
// Error naming the key and the valid names otherwise), converting to the
// enum for switches and comparisons.
template <class E>
class Mode {
 public:
  constexpr Mode(E e) : m_e(e) {}  // NOLINT: implicit by design
  Mode(const char* name) : m_e(parse(name)) {}
  Mode(const std::string& name) : m_e(parse(name.c_str())) {}
  constexpr operator E() const { return m_e; }
  constexpr E value() const { return m_e; }
  const char* name() const {
    for (const auto& [n, e] : ModeNames<E>::table)
      if (e == m_e) return n;
    return "?";
  }
  // By name (tests and messages; the renderers compare enums).
  friend bool operator==(const Mode& m, const char* name) { return std::string(m.name()) == name; }
  static std::vector<std::string> names() {
    std::vector<std::string> v;
    for (const auto& [n, e] : ModeNames<E>::table) v.emplace_back(n);
    return v;
  }

 private:
  static E parse(const char* s) {
    const std::string name = s ? s : "";
    std::string list;
    for (const auto& [n, e] : ModeNames<E>::table) {
      if (name == n) return e;
      list += (list.empty() ? "" : " or ") + std::string(n);
    }
    fail(ModeNames<E>::key, "unknown " + std::string(ModeNames<E>::key) + " '" + name + "' (expected " + list + ")");
  }
  E m_e;
};

}  // namespace optivol
