#include "optivol/optics/transfer_function_2d.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "optivol/error.h"
#include "optivol/util/mapped_file.h"
#include "optivol/util/params.h"

namespace optivol {

namespace {
using nlohmann::json;

std::vector<float> numbers(const json& p, const char* key, size_t n, const std::string& where) {
  if (!p.contains(key)) fail(where, std::string("missing key '") + key + "'");
  const json& a = p[key];
  auto bad = [&] { fail(where, std::string("key '") + key + "' must be " + std::to_string(n) + " numbers"); };
  if (!a.is_array() || a.size() != n) bad();
  std::vector<float> r;
  for (const json& x : a) {
    if (!x.is_number()) bad();
    const double d = x.get<double>();
    if (!std::isfinite(d) || std::fabs(d) > 3e38) fail(where, std::string("key '") + key + "' has a non-finite entry");
    r.push_back(float(d));
  }
  return r;
}
}  // namespace

TransferFunction2D::TransferFunction2D(std::vector<Tf2dPrimitive> prims, const std::string& source)
    : m_prims(std::move(prims)) {
  if (m_prims.empty()) fail(source, "a 2D transfer function needs at least one primitive");
  if (m_prims.size() > 64) fail(source, "at most 64 primitives");
  for (size_t i = 0; i < m_prims.size(); ++i) {
    Tf2dPrimitive& p = m_prims[i];
    const std::string where = "primitive " + std::to_string(i);
    for (float x : {p.a[0], p.a[1], p.b[0], p.b[1], p.c[0], p.c[1]})
      if (!std::isfinite(x)) fail(source, where + ": non-finite coordinates");
    if (!(p.tau >= 0) || !std::isfinite(p.tau)) fail(source, where + ": tau must be finite and >= 0");
    if (!(p.color.x >= 0 && p.color.y >= 0 && p.color.z >= 0) || !std::isfinite(p.color.x + p.color.y + p.color.z))
      fail(source, where + ": colour must be finite and >= 0");
    switch (p.shape) {
      case Tf2dShape::Rectangle:
        if (!(p.a[0] <= p.b[0] && p.a[1] <= p.b[1])) fail(source, where + ": rectangle bounds must be [lo, hi]");
        p.v_lo = p.a[0];
        p.v_hi = p.b[0];
        break;
      case Tf2dShape::Triangle: {
        const double area = (double(p.b[0]) - p.a[0]) * (double(p.c[1]) - p.a[1]) -
                            (double(p.b[1]) - p.a[1]) * (double(p.c[0]) - p.a[0]);
        if (!(std::fabs(area) > 0)) fail(source, where + ": the triangle is degenerate");
        p.v_lo = std::min({p.a[0], p.b[0], p.c[0]});
        p.v_hi = std::max({p.a[0], p.b[0], p.c[0]});
        break;
      }
      case Tf2dShape::Gaussian:
        if (!(p.b[0] > 0 && p.b[1] > 0)) fail(source, where + ": sigma must be > 0");
        p.v_lo = p.a[0] - 3 * p.b[0];
        p.v_hi = p.a[0] + 3 * p.b[0];
        break;
    }
  }
}

TransferFunction2D::TransferFunction2D(std::shared_ptr<const TransferFunction> value,
                                       std::shared_ptr<const TransferFunction> gradient, float unit,
                                       const std::string& source)
    : m_value(std::move(value)), m_gradient(std::move(gradient)), m_unit(unit) {
  if (!(unit > 0) || !std::isfinite(unit)) fail(source, "the unit distance must be finite and > 0");
  for (const auto* f : {m_value.get(), m_gradient.get()})
    for (const TfPoint& p : f->points())
      if (!(p.tau >= 0 && p.tau <= 1))
        fail(source, "opacities must lie in [0, 1] (" + std::to_string(p.tau) + " at " + std::to_string(p.value) + ")");
}

TransferFunction2DView TransferFunction2D::view() const {
  TransferFunction2DView v{m_prims.data(), int32_t(m_prims.size())};
  if (m_value) {
    v.separable = true;
    v.sep.value = m_value->view();
    v.sep.gradient = m_gradient->view();
    v.sep.inv_unit = 1.0f / m_unit;
  }
  return v;
}

std::string TransferFunction2D::content_key() const {
  std::string k;
  auto put = [&](float x) { k.append(reinterpret_cast<const char*>(&x), sizeof x); };
  for (const Tf2dPrimitive& p : m_prims)
    for (float x : {float(p.shape), p.a[0], p.a[1], p.b[0], p.b[1], p.c[0], p.c[1], p.color.x, p.color.y, p.color.z,
                    p.tau, p.v_lo, p.v_hi})
      put(x);
  if (m_value) {
    put(m_unit);
    for (const auto* f : {m_value.get(), m_gradient.get()}) {
      put(-1.0f);  // (a separator)
      for (const TfPoint& p : f->points())
        for (float x : {p.value, p.r, p.g, p.b, p.tau}) put(x);
    }
  }
  return k;
}

// (alpha = a(v) b(g) >= 0 vanishes for every g where a does.)
bool TransferFunction2D::is_zero(float lo, float hi) const { return view().zero_over(lo, hi); }

namespace {
TransferFunction2D parse_2d(const std::string& text, const std::string& source, bool lighting, float* distance) {
  const json j = parse_json(text, source);
  if (!j.is_object() || !j.contains("primitives") || !j["primitives"].is_array())
    fail(source, "a 2D transfer function is an object with an array 'primitives'");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "primitives" && it.key() != "name" && it.key() != "doc" && !(lighting && it.key() == "distance"))
      fail(source,
           "unknown key '" + it.key() +
               (lighting ? "' (expected primitives, distance, name, doc)" : "' (expected primitives, name, doc)"));
  if (distance) {
    *distance = 0;
    if (j.contains("distance")) {
      if (!j["distance"].is_number() || !(j["distance"].get<double>() >= 0))
        fail(source, "key 'distance' must be a number >= 0 (world units; 0: the smallest spacing)");
      *distance = j["distance"].get<float>();
    }
  }
  std::vector<Tf2dPrimitive> prims;
  size_t i = 0;
  for (const json& p : j["primitives"]) {
    const std::string where = source + ": primitive " + std::to_string(i++);
    if (!p.is_object() || !p.contains("shape") || !p["shape"].is_string())
      fail(where, "each primitive is an object with a 'shape'");
    const std::string shape = p["shape"].get<std::string>();
    Tf2dPrimitive q;
    std::vector<std::string> keys = lighting ? std::vector<std::string>{"shape", "diffuse", "specular"}
                                             : std::vector<std::string>{"shape", "color", "tau"};
    if (shape == "rectangle") {
      q.shape = Tf2dShape::Rectangle;
      const auto v = numbers(p, "value", 2, where), g = numbers(p, "gradient", 2, where);
      q.a[0] = v[0];
      q.b[0] = v[1];
      q.a[1] = g[0];
      q.b[1] = g[1];
      keys.insert(keys.end(), {"value", "gradient"});
    } else if (shape == "triangle") {
      q.shape = Tf2dShape::Triangle;
      if (!p.contains("vertices") || !p["vertices"].is_array() || p["vertices"].size() != 3)
        fail(where, "key 'vertices' must be three [value, gradient] pairs");
      float* dst[3] = {q.a, q.b, q.c};
      for (int k = 0; k < 3; ++k) {
        const json& xy = p["vertices"][k];
        if (!xy.is_array() || xy.size() != 2 || !xy[0].is_number() || !xy[1].is_number())
          fail(where, "vertex " + std::to_string(k) + " must be a [value, gradient] pair");
        dst[k][0] = xy[0].get<float>();
        dst[k][1] = xy[1].get<float>();
      }
      keys.push_back("vertices");
    } else if (shape == "gaussian") {
      q.shape = Tf2dShape::Gaussian;
      const auto c = numbers(p, "center", 2, where), s = numbers(p, "sigma", 2, where);
      q.a[0] = c[0];
      q.a[1] = c[1];
      q.b[0] = s[0];
      q.b[1] = s[1];
      keys.insert(keys.end(), {"center", "sigma"});
    } else {
      fail(where, "unknown shape '" + shape + "' (expected rectangle, triangle, gaussian)");
    }
    if (lighting) {
      // Weights as a unit-tau primitive whose "colour" is (diffuse, specular, 0).
      for (const char* k : {"diffuse", "specular"})
        if (!p.contains(k) || !p[k].is_number()) fail(where, std::string("key '") + k + "' must be a number >= 0");
      q.color = Rgb(p["diffuse"].get<float>(), p["specular"].get<float>(), 0.0f);
      q.tau = 1;
    } else {
      const auto col = numbers(p, "color", 3, where);
      q.color = Rgb(col[0], col[1], col[2]);
      if (!p.contains("tau") || !p["tau"].is_number()) fail(where, "key 'tau' must be a number (per world unit)");
      q.tau = p["tau"].get<float>();
    }
    for (auto it = p.begin(); it != p.end(); ++it)
      if (std::find(keys.begin(), keys.end(), it.key()) == keys.end())
        fail(where, "unknown key '" + it.key() + "' for a " + shape);
    prims.push_back(q);
  }
  return TransferFunction2D(std::move(prims), source);
}

}  // namespace

TransferFunction2D parse_transfer_function_2d(const std::string& text, const std::string& source) {
  return parse_2d(text, source, false, nullptr);
}

TransferFunction2D parse_lighting_transfer_function(const std::string& text, const std::string& source,
                                                    float& distance) {
  return parse_2d(text, source, true, &distance);
}

TransferFunction2D load_transfer_function_2d(const std::string& path) {
  return parse_transfer_function_2d(read_text_file(path), path);
}

}  // namespace optivol
