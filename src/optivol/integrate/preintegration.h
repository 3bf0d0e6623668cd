// Host owner of the pre-integration table (survey §2.5; Röttger, Kraus & Ertl
// 2000): (E, T) of a segment with the scalar linear from f_front to f_back over
// length D, sampled on n x n scalars over the field's range and nl lengths up
// to l_max (the longest tet edge, which bounds every chord of a tet).
//
// Built with Weiler et al.'s incremental method (2003): the first length layer
// by the exact linear scheme, then layer k + 1 from layer k, since a segment of
// length (k + 1) dl from f_i to f_j is a segment of length k dl from f_i to
// s = f_i + (f_j - f_i) k / (k + 1), followed by one of length dl from s to
// f_j; both are read from the table, interpolated at s. The error against the
// linear scheme falls as n grows (tests/render/mesh_renderer_test.cpp).
#pragma once

#include <vector>

#include "optivol/integrate/mesh_schemes.h"
#include "optivol/optics/transfer_function.h"

namespace optivol {

class PreintegrationTable {
 public:
  PreintegrationTable(const TransferFunction& tf, float f_lo, float f_hi, float l_max, int n, int nl, int threads);
  PreintegratedView view() const;
  size_t bytes() const { return m_data.size() * sizeof(float); }

 private:
  std::vector<float> m_data;
  int m_n, m_nl;
  float m_f_lo, m_f_hi, m_l_max;
};

}  // namespace optivol
