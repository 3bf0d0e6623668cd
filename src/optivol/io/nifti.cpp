// NIfTI-1 (.nii, .nii.gz, .hdr/.img pair): the 348-byte header, either byte
// order, scl_slope/scl_inter applied (the result is then float32). The grid is
// axis-aligned: spacing from pixdim, origin from the sform (or qform) offset;
// rotations in the orientation matrices are not applied.
#include <cmath>
#include <cstring>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/payload.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

namespace {
struct HeaderBytes {
  uint8_t b[348];
  bool swap = false;
  template <class T>
  T get(size_t off) const {
    T v;
    uint8_t tmp[sizeof(T)];
    std::memcpy(tmp, b + off, sizeof(T));
    if (swap)
      for (size_t a = 0, z = sizeof(T) - 1; a < z; ++a, --z) std::swap(tmp[a], tmp[z]);
    std::memcpy(&v, tmp, sizeof(T));
    return v;
  }
};

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && s.compare(s.size() - e.size(), e.size(), e) == 0;
}
}  // namespace

std::shared_ptr<Volume> read_nifti(const std::string& path) {
  const bool gz = ends_with(path, ".gz") || ends_with(path, ".GZ");
  HeaderBytes h{};
  {
    const MappedFile f(path);
    if (gz) {
      Inflater inf(f.data(), f.size(), path);
      inf.read(h.b, 348);
    } else {
      if (f.size() < 348)
        fail(path, "file is " + std::to_string(f.size()) + " bytes, shorter than a NIfTI-1 header (348)");
      std::memcpy(h.b, f.data(), 348);
    }
  }
  int32_t sizeof_hdr = h.get<int32_t>(0);
  if (sizeof_hdr != 348) {
    h.swap = true;
    sizeof_hdr = h.get<int32_t>(0);
    if (sizeof_hdr != 348) fail(path, "not a NIfTI-1 file (sizeof_hdr is not 348 in either byte order)");
  }
  const std::string magic(reinterpret_cast<const char*>(h.b + 344), 3);
  const bool single = magic == "n+1";
  if (!single && magic != "ni1") fail(path, "bad NIfTI-1 magic (expected n+1 or ni1)");
  const int16_t ndim = h.get<int16_t>(40);
  if (ndim < 3 || ndim > 7) fail(path, "dim[0] = " + std::to_string(ndim) + "; optivol reads 3D volumes");
  for (int a = 4; a <= ndim; ++a)
    if (h.get<int16_t>(40 + 2 * a) > 1)
      fail(path, "dim[" + std::to_string(a) + "] > 1: only 3D scalar volumes are supported");
  PayloadSpec spec;
  for (int a = 0; a < 3; ++a) {
    spec.geometry.dims[a] = h.get<int16_t>(42 + 2 * a);
    const float pd = h.get<float>(80 + 4 * a);
    spec.geometry.spacing[a] = std::isfinite(pd) && pd != 0 ? std::fabs(pd) : 1.0f;
  }
  switch (h.get<int16_t>(70)) {
    case 2: spec.type = StoredType::U8; break;
    case 4: spec.type = StoredType::I16; break;
    case 8: spec.type = StoredType::I32; break;
    case 16: spec.type = StoredType::F32; break;
    case 64: spec.type = StoredType::F64; break;
    case 256: spec.type = StoredType::I8; break;
    case 512: spec.type = StoredType::U16; break;
    case 768: spec.type = StoredType::U32; break;
    default: fail(path, "NIfTI datatype " + std::to_string(h.get<int16_t>(70)) + " is not supported");
  }
  const float slope = h.get<float>(112), inter = h.get<float>(116);
  // NIfTI-1: scl_slope == 0 means no scaling.
  if (std::isfinite(slope) && slope != 0) {
    spec.slope = slope;
    spec.intercept = std::isfinite(inter) ? inter : 0;
  }
  const int16_t qform = h.get<int16_t>(252), sform = h.get<int16_t>(254);
  if (sform > 0) {
    spec.geometry.origin = Vec3(h.get<float>(280 + 12), h.get<float>(296 + 12), h.get<float>(312 + 12));
  } else if (qform > 0) {
    spec.geometry.origin = Vec3(h.get<float>(268), h.get<float>(272), h.get<float>(276));
  }
  spec.big_endian = h.swap ? !(__BYTE_ORDER__ == __ORDER_BIG_ENDIAN__) : (__BYTE_ORDER__ == __ORDER_BIG_ENDIAN__);
  const float vox = h.get<float>(108);
  if (!std::isfinite(vox) || vox < 0) fail(path, "vox_offset is invalid");
  if (single) {
    spec.data_file = path;
    if (single && vox < 352 && vox != 0) fail(path, "vox_offset " + std::to_string(vox) + " lies inside the header");
    const uint64_t off = vox == 0 ? 352 : uint64_t(vox);
    if (gz) {
      spec.gzip = true;
      spec.skip_decoded = off;
    } else {
      spec.offset = off;
    }
  } else {
    // .hdr/.img pair.
    std::string img = path;
    const size_t dot = img.rfind(gz ? ".hdr.gz" : ".hdr");
    if (dot == std::string::npos) fail(path, "ni1 header without a .hdr name");
    img = img.substr(0, dot) + (gz ? ".img.gz" : ".img");
    spec.data_file = img;
    spec.gzip = gz;
    spec.offset = gz ? 0 : uint64_t(vox);
    spec.skip_decoded = gz ? uint64_t(vox) : 0;
  }
  return load_payload(spec, path);
}

}  // namespace optivol
