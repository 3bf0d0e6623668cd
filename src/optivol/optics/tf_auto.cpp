#include "optivol/optics/tf_auto.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "optivol/backend/cpu/parallel.h"
#include "optivol/error.h"

namespace optivol {

namespace {
template <class T>
void derivatives(const Volume& vol, std::vector<float>& d1, std::vector<float>& d2) {
  const GridView<T> g = vol.view<T>();
  const Vec3 h = vol.geometry().spacing;
  const double hx = h.x, hy = h.y, hz = h.z;
  d1.assign(vol.sample_count(), std::numeric_limits<float>::quiet_NaN());
  d2.assign(vol.sample_count(), std::numeric_limits<float>::quiet_NaN());
  parallel_for(size_t(g.nz - 2), 0, [&](size_t kk) {
    const int k = int(kk) + 1;
    for (int j = 1; j < g.ny - 1; ++j)
      for (int i = 1; i < g.nx - 1; ++i) {
        // The data's values (the volume's rescale applied).
        auto f = [&](int a, int b, int c) { return vol.slope() * double(g.at(i + a, j + b, k + c)) + vol.intercept(); };
        const double f0 = f(0, 0, 0);
        const double gx = (f(1, 0, 0) - f(-1, 0, 0)) / (2 * hx), gy = (f(0, 1, 0) - f(0, -1, 0)) / (2 * hy),
                     gz = (f(0, 0, 1) - f(0, 0, -1)) / (2 * hz);
        const double hxx = (f(1, 0, 0) - 2 * f0 + f(-1, 0, 0)) / (hx * hx),
                     hyy = (f(0, 1, 0) - 2 * f0 + f(0, -1, 0)) / (hy * hy),
                     hzz = (f(0, 0, 1) - 2 * f0 + f(0, 0, -1)) / (hz * hz);
        const double hxy = (f(1, 1, 0) - f(1, -1, 0) - f(-1, 1, 0) + f(-1, -1, 0)) / (4 * hx * hy),
                     hxz = (f(1, 0, 1) - f(1, 0, -1) - f(-1, 0, 1) + f(-1, 0, -1)) / (4 * hx * hz),
                     hyz = (f(0, 1, 1) - f(0, 1, -1) - f(0, -1, 1) + f(0, -1, -1)) / (4 * hy * hz);
        const double g2 = gx * gx + gy * gy + gz * gz;
        // Second derivative along the gradient: g^T H g / |g|^2.
        const double q = g2 > 0 ? (gx * (hxx * gx + hxy * gy + hxz * gz) + gy * (hxy * gx + hyy * gy + hyz * gz) +
                                   gz * (hxz * gx + hyz * gy + hzz * gz)) /
                                      g2
                                : 0.0;
        const size_t idx = g.index(i, j, k);
        d1[idx] = float(std::sqrt(g2));
        d2[idx] = float(q);
      }
  });
}

double percentile(std::vector<float> x, double p) {
  if (x.empty()) return 0;
  const size_t k = std::min(x.size() - 1, size_t(p * double(x.size())));
  std::nth_element(x.begin(), x.begin() + std::ptrdiff_t(k), x.end());
  return x[k];
}
}  // namespace

TfAuto tf_auto(const Volume& vol, const TfAutoOptions& o, const std::string& source) {
  const auto& d = vol.geometry().dims;
  if (d[0] < 3 || d[1] < 3 || d[2] < 3) fail(source, "tf auto needs at least 3 samples per axis");
  if (o.bins < 8 || o.bins > 512) fail(source, "bins must be in [8, 512]");
  if (!(o.alpha_max > 0 && o.alpha_max < 1)) fail(source, "the peak opacity must be in (0, 1)");
  if (!(o.width >= 0) || !(o.min_gradient >= 0)) fail(source, "width and min_gradient must be >= 0");
  TfAuto a;
  a.bins = o.bins;
  std::vector<float> d1, d2;
  switch (vol.dtype()) {
    case DType::U8: derivatives<uint8_t>(vol, d1, d2); break;
    case DType::I16: derivatives<int16_t>(vol, d1, d2); break;
    case DType::U16: derivatives<uint16_t>(vol, d1, d2); break;
    case DType::F32: derivatives<float>(vol, d1, d2); break;
  }
  auto value = [&](size_t i) { return vol.value_at(i); };  // the data's values
  // Axis ranges: all values; f' and |f''| up to their 99.9th percentile (a
  // few outliers would otherwise squeeze the histogram into one bin).
  std::vector<size_t> inner;
  inner.reserve(vol.sample_count());
  float vlo = std::numeric_limits<float>::infinity(), vhi = -vlo;
  std::vector<float> s1, s2;
  const size_t stride = std::max<size_t>(1, vol.sample_count() / 1000000);
  for (size_t i = 0; i < d1.size(); ++i) {
    if (std::isnan(d1[i])) continue;
    const float v = value(i);
    if (!std::isfinite(v) || !std::isfinite(d1[i]) || !std::isfinite(d2[i]))
      fail(source, "non-finite samples or derivatives (sample " + std::to_string(i) + ")");
    inner.push_back(i);
    vlo = std::min(vlo, v);
    vhi = std::max(vhi, v);
    if (i % stride == 0) {
      s1.push_back(d1[i]);
      s2.push_back(std::fabs(d2[i]));
    }
  }
  if (!(vhi > vlo)) fail(source, "the volume's interior is constant: no boundaries to find");
  a.v_lo = vlo;
  a.v_hi = vhi;
  a.g_hi = float(std::max(percentile(s1, 0.999), 1e-30));
  const double hm = std::max(percentile(s2, 0.999), 1e-30);
  a.h_lo = float(-hm);
  a.h_hi = float(hm);
  const int B = o.bins;
  a.histogram.assign(size_t(B) * B * B, 0);
  a.g.assign(size_t(B), 0);
  a.h.assign(size_t(B), 0);
  a.count.assign(size_t(B), 0);
  auto bin = [B](double x, double lo, double hi) {
    int b = int((x - lo) / (hi - lo) * B);
    return b < 0 ? 0 : (b >= B ? B - 1 : b);
  };
  for (size_t i : inner) {
    const int bv = bin(value(i), vlo, vhi), bg = bin(d1[i], 0, a.g_hi), bh = bin(d2[i], a.h_lo, a.h_hi);
    ++a.histogram[size_t(bv) + size_t(B) * (size_t(bg) + size_t(B) * size_t(bh))];
    a.g[size_t(bv)] += d1[i];
    a.h[size_t(bv)] += d2[i];
    a.count[size_t(bv)] += 1;
  }
  // Bins with under 10 voxels are too noisy for an average.
  double gmax = 0, hmax = -1e300, hmin = 1e300;
  for (int b = 0; b < B; ++b) {
    if (a.count[size_t(b)] < 10) {
      a.g[size_t(b)] = a.h[size_t(b)] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    a.g[size_t(b)] /= a.count[size_t(b)];
    a.h[size_t(b)] /= a.count[size_t(b)];
    gmax = std::max(gmax, a.g[size_t(b)]);
    hmax = std::max(hmax, a.h[size_t(b)]);
    hmin = std::min(hmin, a.h[size_t(b)]);
  }
  if (!(gmax > 0) || !(hmax > hmin)) fail(source, "no boundaries found (the gradient or its derivative vanishes)");
  a.sigma = 2 * gmax / (std::sqrt(std::exp(1.0)) * (hmax - hmin));
  const double w = o.width > 0 ? o.width : a.sigma;
  const double gmin = o.min_gradient > 0 ? o.min_gradient : 0.05 * gmax;
  a.position.assign(size_t(B), std::numeric_limits<double>::quiet_NaN());
  a.alpha.assign(size_t(B), 0);
  for (int b = 0; b < B; ++b) {
    const double g = a.g[size_t(b)];
    if (!(g >= gmin)) continue;
    const double p = -a.sigma * a.sigma * a.h[size_t(b)] / g;
    a.position[size_t(b)] = p;
    a.alpha[size_t(b)] = o.alpha_max * std::max(0.0, 1 - std::fabs(p) / w);
  }
  // The TF: one point per bin centre, tau from alpha over the smallest spacing.
  const Vec3 sp = vol.geometry().spacing;
  const double s = std::min(sp.x, std::min(sp.y, sp.z));
  std::vector<TfPoint> pts;
  for (int b = 0; b < B; ++b) {
    const float v = float(vlo + (b + 0.5) * (vhi - vlo) / B), t = float(b) / float(B - 1);
    const float tau = float(-std::log(1 - a.alpha[size_t(b)]) / s);
    pts.push_back({v, 0.9f + 0.1f * t, 0.6f + 0.4f * t, 0.45f + 0.5f * t, tau});
  }
  a.tf = TransferFunction(pts, false, source);
  return a;
}

std::string tf_auto_json(const TfAuto& a, const std::string& source) {
  std::string out = "{\n  \"name\": \"Kindlmann-Durkin boundary TF of " + source + "\",\n";
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "  \"doc\": \"tau per world unit; boundary width sigma = %.6g; opacity where the distance "
                "-sigma^2 h(v)/g(v) to a boundary is small\",\n",
                a.sigma);
  out += buf;
  out += "  \"points\": [\n";
  const auto& p = a.tf.points();
  for (size_t i = 0; i < p.size(); ++i) {
    std::snprintf(buf, sizeof buf, "    [%.9g, %.6g, %.6g, %.6g, %.9g]%s\n", p[i].value, p[i].r, p[i].g, p[i].b,
                  p[i].tau, i + 1 < p.size() ? "," : "");
    out += buf;
  }
  out += "  ]\n}\n";
  return out;
}

Image tf_auto_plot(const TfAuto& a) {
  const int B = a.bins, S = 2;  // pixels per bin
  const int pw = B * S, gap = 8, strip = 64;
  Image img(2 * pw + gap, pw + gap + strip);
  for (float& x : img.rgba) x = 0.02f;
  // Projections over the third axis.
  std::vector<double> vg(size_t(B) * B, 0), vh(size_t(B) * B, 0);
  for (int c = 0; c < B; ++c)
    for (int b = 0; b < B; ++b)
      for (int v = 0; v < B; ++v) {
        const double n = a.histogram[size_t(v) + size_t(B) * (size_t(b) + size_t(B) * size_t(c))];
        vg[size_t(v) + size_t(B) * size_t(b)] += n;
        vh[size_t(v) + size_t(B) * size_t(c)] += n;
      }
  auto draw = [&](const std::vector<double>& p, int x0) {
    double m = 0;
    for (double n : p) m = std::max(m, n);
    const double lm = std::log1p(m);
    for (int b = 0; b < B; ++b)
      for (int v = 0; v < B; ++v) {
        const float l = lm > 0 ? float(std::log1p(p[size_t(v) + size_t(B) * size_t(b)]) / lm) : 0.0f;
        for (int dy = 0; dy < S; ++dy)
          for (int dx = 0; dx < S; ++dx) {
            float* px = img.pixel(x0 + v * S + dx, pw - 1 - (b * S + dy));
            px[0] = px[1] = px[2] = l * l;  // darker low counts
            px[3] = 1;
          }
      }
  };
  draw(vg, 0);
  draw(vh, pw + gap);
  auto mark = [&](int x, int y, float r, float g, float b) {
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
    float* px = img.pixel(x, y);
    px[0] = r;
    px[1] = g;
    px[2] = b;
    px[3] = 1;
  };
  for (int v = 0; v < B; ++v) {
    for (int dx = 0; dx < S; ++dx) {
      const int x = v * S + dx;
      if (std::isfinite(a.g[size_t(v)])) mark(x, pw - 1 - int(a.g[size_t(v)] / a.g_hi * pw), 1.0f, 0.2f, 0.1f);
      if (std::isfinite(a.h[size_t(v)]))
        mark(pw + gap + x, pw - 1 - int((a.h[size_t(v)] - a.h_lo) / (a.h_hi - a.h_lo) * pw), 1.0f, 0.2f, 0.1f);
      const int ya = pw + gap + strip - 1 - int(a.alpha[size_t(v)] * (strip - 1));
      for (int y = ya; y < pw + gap + strip; ++y) {
        mark(x, y, 0.9f, 0.8f, 0.3f);
        mark(pw + gap + x, y, 0.9f, 0.8f, 0.3f);
      }
    }
  }
  return img;
}

}  // namespace optivol
