#include "optivol/traverse/bvh.h"

#include <algorithm>
#include <cmath>

namespace optivol {

namespace {
struct Box {
  Vec3 lo{FLT_MAX}, hi{-FLT_MAX};
  void add(Vec3 p) {
    lo = vmin(lo, p);
    hi = vmax(hi, p);
  }
  void add(const Box& b) {
    lo = vmin(lo, b.lo);
    hi = vmax(hi, b.hi);
  }
  float area() const {
    if (!(lo.x <= hi.x)) return 0.0f;
    const Vec3 e = hi - lo;
    return 2.0f * (e.x * e.y + e.y * e.z + e.z * e.x);
  }
};

constexpr int kLeaf = 4;
constexpr int kBins = 16;
constexpr int kMaxDepth = 56;  // the query's stack holds 64 entries

struct Builder {
  std::vector<Box> box;      // per face (original order)
  std::vector<Vec3> centre;  // per face
  std::vector<int32_t> idx;  // face order, partitioned in place
  std::vector<BvhNode> nodes;
  float pad = 0;
  int depth = 0;

  void set_box(BvhNode& n, const Box& b) const {
    for (int a = 0; a < 3; ++a) {
      n.lo[a] = b.lo[a] - pad;
      n.hi[a] = b.hi[a] + pad;
    }
  }

  void build(int32_t begin, int32_t end, int level) {
    depth = std::max(depth, level);
    const int32_t self = int32_t(nodes.size());
    nodes.push_back({});
    Box b, cb;
    for (int32_t i = begin; i < end; ++i) {
      b.add(box[size_t(idx[size_t(i)])]);
      cb.add(centre[size_t(idx[size_t(i)])]);
    }
    const int32_t n = end - begin;
    int32_t mid = begin;
    if (n > kLeaf && level < kMaxDepth) {
      // The SAH-best bin boundary along the widest centroid axis; the median
      // when the centroids coincide or no boundary beats a leaf.
      int axis = 0;
      const Vec3 ext = cb.hi - cb.lo;
      if (ext.y > ext[axis]) axis = 1;
      if (ext.z > ext[axis]) axis = 2;
      if (ext[axis] > 0) {
        const float scale = float(kBins) / ext[axis];
        auto bin_of = [&](int32_t f) {
          return std::min(kBins - 1, int((centre[size_t(f)][axis] - cb.lo[axis]) * scale));
        };
        Box bins[kBins];
        int32_t count[kBins] = {};
        for (int32_t i = begin; i < end; ++i) {
          const int k = bin_of(idx[size_t(i)]);
          bins[k].add(box[size_t(idx[size_t(i)])]);
          ++count[k];
        }
        float best = FLT_MAX;
        int best_k = -1;
        for (int k = 1; k < kBins; ++k) {
          Box l, r;
          int32_t nl = 0, nr = 0;
          for (int j = 0; j < k; ++j) l.add(bins[j]), nl += count[j];
          for (int j = k; j < kBins; ++j) r.add(bins[j]), nr += count[j];
          if (nl == 0 || nr == 0) continue;
          const float cost = l.area() * float(nl) + r.area() * float(nr);
          if (cost < best) best = cost, best_k = k;
        }
        if (best_k > 0)
          mid = int32_t(
              std::partition(idx.begin() + begin, idx.begin() + end, [&](int32_t f) { return bin_of(f) < best_k; }) -
              idx.begin());
      }
      if (mid <= begin || mid >= end) mid = begin + n / 2;
    }
    if (mid <= begin || mid >= end) {
      BvhNode& leaf = nodes[size_t(self)];
      set_box(leaf, b);
      leaf.first = begin;
      leaf.count = n;
      return;
    }
    build(begin, mid, level + 1);
    const int32_t right = int32_t(nodes.size());
    build(mid, end, level + 1);
    BvhNode& inner = nodes[size_t(self)];
    set_box(inner, b);
    inner.first = right;
    inner.count = 0;
  }
};
}  // namespace

BoundaryBvh build_boundary_bvh(std::vector<BoundaryFace> faces, const std::vector<Vec3>& points) {
  BoundaryBvh out;
  if (faces.empty()) return out;
  Builder b;
  const size_t n = faces.size();
  b.box.resize(n);
  b.centre.resize(n);
  b.idx.resize(n);
  Box all;
  for (size_t i = 0; i < n; ++i) {
    Box fb;
    for (int k = 0; k < 3; ++k) fb.add(points[size_t(faces[i].v[k])]);
    b.box[i] = fb;
    b.centre[i] = (fb.lo + fb.hi) * 0.5f;
    b.idx[i] = int32_t(i);
    all.add(fb);
  }
  // Padding against rounding in the slab test: far above the float rounding
  // of coordinates of this size, far below any cell.
  const float mag = std::max({std::fabs(all.lo.x), std::fabs(all.lo.y), std::fabs(all.lo.z), std::fabs(all.hi.x),
                              std::fabs(all.hi.y), std::fabs(all.hi.z), length(all.hi - all.lo)});
  b.pad = 1e-5f * mag;
  b.nodes.reserve(2 * n / kLeaf + 1);
  b.build(0, int32_t(n), 0);
  out.faces.resize(n);
  for (size_t i = 0; i < n; ++i) out.faces[i] = faces[size_t(b.idx[i])];
  out.nodes = std::move(b.nodes);
  out.depth = b.depth;
  return out;
}

}  // namespace optivol
