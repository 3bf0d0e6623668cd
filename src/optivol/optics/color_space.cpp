#include "optivol/optics/color_space.h"

#include <algorithm>
#include <cmath>

#include "optivol/error.h"

namespace optivol {

ColorSpace parse_color_space(const std::string& name, const std::string& where) {
  if (name == "RGB") return ColorSpace::RGB;
  if (name == "HSV") return ColorSpace::HSV;
  if (name == "Lab" || name == "CIELAB") return ColorSpace::Lab;
  if (name == "Diverging") return ColorSpace::Diverging;
  fail(where, "ColorSpace '" + name + "' is not one optivol interpolates (RGB, HSV, Lab, CIELAB, Diverging)");
}

namespace {
constexpr double kPi = 3.14159265358979323846;

// HSV with h in [0, 1) (the hexcone).
void rgb_to_hsv(const Rgb64& c, double& h, double& s, double& v) {
  const double mx = std::max({c.r, c.g, c.b}), mn = std::min({c.r, c.g, c.b});
  v = mx;
  s = mx > 0 ? (mx - mn) / mx : 0;
  if (s > 0) {
    const double d = mx - mn;
    if (c.r == mx)
      h = (c.g - c.b) / d / 6.0;
    else if (c.g == mx)
      h = 1.0 / 3.0 + (c.b - c.r) / d / 6.0;
    else
      h = 2.0 / 3.0 + (c.r - c.g) / d / 6.0;
    if (h < 0) h += 1.0;
  } else {
    h = 0;
  }
}
Rgb64 hsv_to_rgb(double h, double s, double v) {
  const double sixth = 1.0 / 6.0;
  double r, g, b;
  if (h <= sixth) {
    r = 1, g = h / sixth, b = 0;
  } else if (h <= 2 * sixth) {
    r = 1 - (h - sixth) / sixth, g = 1, b = 0;
  } else if (h <= 3 * sixth) {
    r = 0, g = 1, b = (h - 2 * sixth) / sixth;
  } else if (h <= 4 * sixth) {
    r = 0, g = 1 - (h - 3 * sixth) / sixth, b = 1;
  } else if (h <= 5 * sixth) {
    r = (h - 4 * sixth) / sixth, g = 0, b = 1;
  } else {
    r = 1, g = 0, b = 1 - (h - 5 * sixth) / sixth;
  }
  return {(s * r + 1 - s) * v, (s * g + 1 - s) * v, (s * b + 1 - s) * v};
}

// sRGB <-> CIE XYZ (D65, 2 degree observer) <-> CIELAB.
constexpr double kWhite[3] = {0.9505, 1.000, 1.089};
double to_linear(double c) { return c > 0.04045 ? std::pow((c + 0.055) / 1.055, 2.4) : c / 12.92; }
double to_display(double c) { return c > 0.0031308 ? 1.055 * std::pow(c, 1 / 2.4) - 0.055 : 12.92 * c; }
double lab_f(double t) { return t > 0.008856 ? std::cbrt(t) : 7.787 * t + 16.0 / 116.0; }
double lab_f_inv(double t) {
  const double t3 = t * t * t;
  return t3 > 0.008856 ? t3 : (t - 16.0 / 116.0) / 7.787;
}
void rgb_to_lab(const Rgb64& c, double lab[3]) {
  const double r = to_linear(c.r), g = to_linear(c.g), b = to_linear(c.b);
  const double xyz[3] = {r * 0.4124 + g * 0.3576 + b * 0.1805, r * 0.2126 + g * 0.7152 + b * 0.0722,
                         r * 0.0193 + g * 0.1192 + b * 0.9505};
  const double fx = lab_f(xyz[0] / kWhite[0]), fy = lab_f(xyz[1] / kWhite[1]), fz = lab_f(xyz[2] / kWhite[2]);
  lab[0] = 116 * fy - 16;
  lab[1] = 500 * (fx - fy);
  lab[2] = 200 * (fy - fz);
}
Rgb64 lab_to_rgb(const double lab[3]) {
  const double fy = (lab[0] + 16) / 116, fx = lab[1] / 500 + fy, fz = fy - lab[2] / 200;
  const double x = kWhite[0] * lab_f_inv(fx), y = kWhite[1] * lab_f_inv(fy), z = kWhite[2] * lab_f_inv(fz);
  double r = to_display(x * 3.2406 + y * -1.5372 + z * -0.4986);
  double g = to_display(x * -0.9689 + y * 1.8758 + z * 0.0415);
  double b = to_display(x * 0.0557 + y * -0.2040 + z * 1.0570);
  // Out of gamut: scaled down into [0, 1] by the largest channel, then clipped at 0.
  const double mx = std::max({r, g, b});
  if (mx > 1) r /= mx, g /= mx, b /= mx;
  return {std::max(r, 0.0), std::max(g, 0.0), std::max(b, 0.0)};
}

// Moreland's Msh (magnitude, saturation, hue) of CIELAB ("Diverging Color
// Maps for Scientific Visualization", 2009).
void rgb_to_msh(const Rgb64& c, double msh[3]) {
  double lab[3];
  rgb_to_lab(c, lab);
  msh[0] = std::sqrt(lab[0] * lab[0] + lab[1] * lab[1] + lab[2] * lab[2]);
  msh[1] = msh[0] > 0.001 ? std::acos(lab[0] / msh[0]) : 0;
  msh[2] = msh[1] > 0.001 ? std::atan2(lab[2], lab[1]) : 0;
}
Rgb64 msh_to_rgb(const double msh[3]) {
  const double lab[3] = {msh[0] * std::cos(msh[1]), msh[0] * std::sin(msh[1]) * std::cos(msh[2]),
                         msh[0] * std::sin(msh[1]) * std::sin(msh[2])};
  return lab_to_rgb(lab);
}
double angle_diff(double a, double b) {
  double d = std::fabs(a - b);
  while (d >= 2 * kPi) d -= 2 * kPi;
  return d > kPi ? 2 * kPi - d : d;
}
// A hue for an unsaturated end (its own is undefined), spun from the
// saturated end's so that the perceptual change stays near constant.
double adjust_hue(const double msh[3], double unsat_m) {
  if (msh[0] >= unsat_m - 0.1) return msh[2];
  const double spin = msh[1] * std::sqrt(unsat_m * unsat_m - msh[0] * msh[0]) / (msh[0] * std::sin(msh[1]));
  return msh[2] > -0.3 * kPi ? msh[2] + spin : msh[2] - spin;
}
Rgb64 diverging(Rgb64 a, Rgb64 b, double s) {
  double m1[3], m2[3];
  rgb_to_msh(a, m1);
  rgb_to_msh(b, m2);
  // Distinct saturated ends: white (M at least 88) in the middle.
  if (m1[1] > 0.05 && m2[1] > 0.05 && angle_diff(m1[2], m2[2]) > 0.33 * kPi) {
    const double mid = std::max({m1[0], m2[0], 88.0});
    if (s < 0.5) {
      m2[0] = mid, m2[1] = 0, m2[2] = 0;
      s = 2 * s;
    } else {
      m1[0] = mid, m1[1] = 0, m1[2] = 0;
      s = 2 * s - 1;
    }
  }
  if (m1[1] < 0.05 && m2[1] > 0.05)
    m1[2] = adjust_hue(m2, m1[0]);
  else if (m2[1] < 0.05 && m1[1] > 0.05)
    m2[2] = adjust_hue(m1, m2[0]);
  const double m[3] = {(1 - s) * m1[0] + s * m2[0], (1 - s) * m1[1] + s * m2[1], (1 - s) * m1[2] + s * m2[2]};
  return msh_to_rgb(m);
}
}  // namespace

Rgb64 interpolate_color(ColorSpace space, Rgb64 a, Rgb64 b, double s) {
  switch (space) {
    case ColorSpace::RGB: return {a.r + s * (b.r - a.r), a.g + s * (b.g - a.g), a.b + s * (b.b - a.b)};
    case ColorSpace::HSV: {
      double h1, s1, v1, h2, s2, v2;
      rgb_to_hsv(a, h1, s1, v1);
      rgb_to_hsv(b, h2, s2, v2);
      return hsv_to_rgb(h1 + s * (h2 - h1), s1 + s * (s2 - s1), v1 + s * (v2 - v1));
    }
    case ColorSpace::Lab: {
      double l1[3], l2[3];
      rgb_to_lab(a, l1);
      rgb_to_lab(b, l2);
      const double l[3] = {l1[0] + s * (l2[0] - l1[0]), l1[1] + s * (l2[1] - l1[1]), l1[2] + s * (l2[2] - l1[2])};
      return lab_to_rgb(l);
    }
    case ColorSpace::Diverging: return diverging(a, b, s);
  }
  return a;
}

}  // namespace optivol
