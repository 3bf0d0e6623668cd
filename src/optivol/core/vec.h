// Small fixed-size vectors for kernels: plain data, no exceptions, no heap.
#pragma once

#include <cmath>
#include <cstdint>

#include "optivol/core/hd.h"

namespace optivol {

struct Vec3 {
  float x = 0, y = 0, z = 0;
  OPTIVOL_HD constexpr Vec3() = default;
  OPTIVOL_HD constexpr Vec3(float x_, float y_, float z_) : x(x_), y(y_), z(z_) {}
  OPTIVOL_HD constexpr explicit Vec3(float s) : x(s), y(s), z(s) {}
  OPTIVOL_HD constexpr float operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  OPTIVOL_HD constexpr float& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
  OPTIVOL_HD constexpr bool operator==(const Vec3&) const = default;
};

OPTIVOL_HD constexpr Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
OPTIVOL_HD constexpr Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
OPTIVOL_HD constexpr Vec3 operator-(Vec3 a) { return {-a.x, -a.y, -a.z}; }
OPTIVOL_HD constexpr Vec3 operator*(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
OPTIVOL_HD constexpr Vec3 operator*(Vec3 a, float s) { return {a.x * s, a.y * s, a.z * s}; }
OPTIVOL_HD constexpr Vec3 operator*(float s, Vec3 a) { return a * s; }
OPTIVOL_HD constexpr Vec3 operator/(Vec3 a, float s) { return a * (1.0f / s); }
OPTIVOL_HD constexpr Vec3& operator+=(Vec3& a, Vec3 b) {
  a = a + b;
  return a;
}
OPTIVOL_HD constexpr Vec3& operator*=(Vec3& a, float s) {
  a = a * s;
  return a;
}
OPTIVOL_HD constexpr float dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
OPTIVOL_HD constexpr Vec3 cross(Vec3 a, Vec3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
OPTIVOL_HD inline float length(Vec3 a) { return std::sqrt(dot(a, a)); }
OPTIVOL_HD inline Vec3 normalize(Vec3 a) { return a / length(a); }
OPTIVOL_HD constexpr Vec3 vmin(Vec3 a, Vec3 b) {
  return {a.x < b.x ? a.x : b.x, a.y < b.y ? a.y : b.y, a.z < b.z ? a.z : b.z};
}
OPTIVOL_HD constexpr Vec3 vmax(Vec3 a, Vec3 b) {
  return {a.x > b.x ? a.x : b.x, a.y > b.y ? a.y : b.y, a.z > b.z ? a.z : b.z};
}

struct Vec3i {
  int32_t x = 0, y = 0, z = 0;
};

// An RGB radiance / colour triple. The spectral issue generalises this to a
// sampled Spectrum; kernels only use the arithmetic below.
using Rgb = Vec3;

}  // namespace optivol
