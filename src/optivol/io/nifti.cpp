// NIfTI-1 and NIfTI-2 (.nii, .nii.gz, .hdr/.img pair): the 348- or 540-byte
// header in either byte order, scl_slope/scl_inter kept as the volume's
// rescale, and the full index-to-world affine in NIfTI's RAS world.
//
// Which affine: the standard defines the qform (a rotation quaternion, qfac
// and pixdim: "method 2") and the sform (a general affine: "method 3"), each
// with a code, but does not rank them. optivol chooses as nibabel's
// Nifti1Header.get_best_affine does: the sform when sform_code is not 0, else
// the qform when qform_code is not 0, else nibabel's base affine (pixdim on the
// diagonal, x flipped, the volume's centre at the origin), which differs from
// the standard's method 1 (x = pixdim i, no flip). The qform's quaternion is
// completed with a = sqrt(1 - b^2 - c^2 - d^2) (0 when rounding makes that
// negative) and turned into a rotation normalised by the quaternion's length,
// as nibabel's quat2mat; qfac (pixdim[0]) other than -1 counts as 1; negative
// pixdims count by their magnitude. xyzt_units: the world is in millimetres,
// so metres and micrometres are scaled (nibabel leaves them as stored;
// Readers.NiftiAffinesMatchNibabel scales its affine the same way).
#include <cmath>
#include <cstring>

#include "optivol/error.h"
#include "optivol/io/formats.h"
#include "optivol/io/payload.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

namespace {
constexpr size_t kMaxHeader = 540;

struct HeaderBytes {
  uint8_t b[kMaxHeader];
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

// The header's fields, of either version, widened to the NIfTI-2 types.
struct NiftiFields {
  int version = 1;
  bool single = true;  // n+1 / n+2 (one file) or ni1 / ni2 (.hdr + .img)
  int64_t dim[8];
  double pixdim[8];
  int16_t datatype;
  double vox_offset, scl_slope, scl_inter;
  int32_t qform_code, sform_code;
  double quatern[3], qoffset[3], srow[3][4];
  int32_t xyzt_units;
};

NiftiFields fields(const HeaderBytes& h, int version) {
  NiftiFields f;
  f.version = version;
  if (version == 1) {
    for (int a = 0; a < 8; ++a) f.dim[a] = h.get<int16_t>(40 + 2 * a), f.pixdim[a] = h.get<float>(76 + 4 * a);
    f.datatype = h.get<int16_t>(70);
    f.vox_offset = h.get<float>(108);
    f.scl_slope = h.get<float>(112), f.scl_inter = h.get<float>(116);
    f.qform_code = h.get<int16_t>(252), f.sform_code = h.get<int16_t>(254);
    for (int a = 0; a < 3; ++a) f.quatern[a] = h.get<float>(256 + 4 * a), f.qoffset[a] = h.get<float>(268 + 4 * a);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) f.srow[r][c] = h.get<float>(280 + 16 * r + 4 * c);
    f.xyzt_units = h.b[123];
    const std::string magic(reinterpret_cast<const char*>(h.b + 344), 3);
    f.single = magic == "n+1";
  } else {
    for (int a = 0; a < 8; ++a) f.dim[a] = h.get<int64_t>(16 + 8 * a), f.pixdim[a] = h.get<double>(104 + 8 * a);
    f.datatype = h.get<int16_t>(12);
    f.vox_offset = double(h.get<int64_t>(168));
    f.scl_slope = h.get<double>(176), f.scl_inter = h.get<double>(184);
    f.qform_code = h.get<int32_t>(344), f.sform_code = h.get<int32_t>(348);
    for (int a = 0; a < 3; ++a) f.quatern[a] = h.get<double>(352 + 8 * a), f.qoffset[a] = h.get<double>(376 + 8 * a);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) f.srow[r][c] = h.get<double>(400 + 32 * r + 8 * c);
    f.xyzt_units = h.get<int32_t>(500);
    const std::string magic(reinterpret_cast<const char*>(h.b + 4), 3);
    f.single = magic == "n+2";
  }
  return f;
}

// The index-to-world affine nibabel's get_best_affine gives (see the top).
void best_affine(const NiftiFields& f, const int64_t n[3], double M[9], double t[3]) {
  double pd[3];
  for (int a = 0; a < 3; ++a) pd[a] = std::isfinite(f.pixdim[1 + a]) ? std::fabs(f.pixdim[1 + a]) : 0.0;
  if (f.sform_code != 0) {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) M[3 * r + c] = f.srow[r][c];
      t[r] = f.srow[r][3];
    }
  } else if (f.qform_code != 0) {
    const double b = f.quatern[0], c = f.quatern[1], d = f.quatern[2];
    const double w2 = 1.0 - (b * b + c * c + d * d);
    const double a = w2 > 0 ? std::sqrt(w2) : 0.0;
    const double nq = a * a + b * b + c * c + d * d, s = nq > 0 ? 2.0 / nq : 0.0;
    // The rotation of the unit quaternion (a, b, c, d) (nibabel's quat2mat).
    const double R[9] = {1 - s * (c * c + d * d), s * (b * c - a * d),     s * (b * d + a * c),
                         s * (b * c + a * d),     1 - s * (b * b + d * d), s * (c * d - a * b),
                         s * (b * d - a * c),     s * (c * d + a * b),     1 - s * (b * b + c * c)};
    const double qfac = f.pixdim[0] == -1.0 ? -1.0 : 1.0;
    const double col[3] = {pd[0], pd[1], pd[2] * qfac};
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) M[3 * r + k] = R[3 * r + k] * col[k];
      t[r] = f.qoffset[r];
    }
  } else {
    // nibabel's shape_zoom_affine with its default x flip.
    const double z[3] = {-pd[0], pd[1], pd[2]};
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) M[3 * r + k] = r == k ? z[r] : 0.0;
      t[r] = -double(n[r] - 1) / 2.0 * z[r];
    }
  }
  // xyzt_units (bits 0-2): 1 metre, 2 millimetre, 3 micrometre; unknown (0)
  // counts as millimetres.
  const int unit = f.xyzt_units & 7;
  const double mm = unit == 1 ? 1000.0 : (unit == 3 ? 1e-3 : 1.0);
  for (int k = 0; k < 9; ++k) M[k] *= mm;
  for (int r = 0; r < 3; ++r) t[r] *= mm;
}
}  // namespace

std::shared_ptr<Volume> read_nifti(const std::string& path) {
  const bool gz = path.ends_with(".gz") || path.ends_with(".GZ");
  HeaderBytes h{};
  int version = 0;
  {
    const MappedFile f(path);
    auto which = [&](int32_t sizeof_hdr) { return sizeof_hdr == 348 ? 1 : (sizeof_hdr == 540 ? 2 : 0); };
    if (gz) {
      Inflater inf(f.data(), f.size(), path);
      inf.read(h.b, 4);
      version = which(h.get<int32_t>(0));
      if (!version) h.swap = true, version = which(h.get<int32_t>(0));
      if (version) inf.read(h.b + 4, (version == 1 ? 348 : 540) - 4);
    } else {
      if (f.size() < 4) fail(path, "file is " + std::to_string(f.size()) + " bytes, shorter than a NIfTI header");
      std::memcpy(h.b, f.data(), 4);
      version = which(h.get<int32_t>(0));
      if (!version) h.swap = true, version = which(h.get<int32_t>(0));
      const size_t need = version == 2 ? 540 : 348;
      if (version && f.size() < need)
        fail(path, "file is " + std::to_string(f.size()) + " bytes, shorter than a NIfTI-" + std::to_string(version) +
                       " header (" + std::to_string(need) + ")");
      if (version) std::memcpy(h.b, f.data(), need);
    }
  }
  if (!version) fail(path, "not a NIfTI file (sizeof_hdr is neither 348 nor 540 in either byte order)");
  const std::string magic = version == 1 ? std::string(reinterpret_cast<const char*>(h.b + 344), 3)
                                         : std::string(reinterpret_cast<const char*>(h.b + 4), 3);
  if (version == 1 && magic != "n+1" && magic != "ni1") fail(path, "bad NIfTI-1 magic (expected n+1 or ni1)");
  if (version == 2 && magic != "n+2" && magic != "ni2") fail(path, "bad NIfTI-2 magic (expected n+2 or ni2)");
  const NiftiFields f = fields(h, version);
  const int64_t ndim = f.dim[0];
  if (ndim < 3 || ndim > 7) fail(path, "dim[0] = " + std::to_string(ndim) + "; optivol reads 3D volumes");
  for (int a = 4; a <= ndim; ++a)
    if (f.dim[a] > 1) fail(path, "dim[" + std::to_string(a) + "] > 1: only 3D scalar volumes are supported");
  PayloadSpec spec;
  for (int a = 0; a < 3; ++a) spec.geometry.dims[a] = f.dim[1 + a];
  // Dims are checked before the affine (its base form divides by them).
  validate_geometry(spec.geometry, DType::U8, path);
  switch (f.datatype) {
    case 2: spec.type = StoredType::U8; break;
    case 4: spec.type = StoredType::I16; break;
    case 8: spec.type = StoredType::I32; break;
    case 16: spec.type = StoredType::F32; break;
    case 64: spec.type = StoredType::F64; break;
    case 256: spec.type = StoredType::I8; break;
    case 512: spec.type = StoredType::U16; break;
    case 768: spec.type = StoredType::U32; break;
    default: fail(path, "NIfTI datatype " + std::to_string(f.datatype) + " is not supported");
  }
  // scl_slope == 0 (or not finite) means no scaling.
  if (std::isfinite(f.scl_slope) && f.scl_slope != 0) {
    spec.slope = f.scl_slope;
    spec.intercept = std::isfinite(f.scl_inter) ? f.scl_inter : 0;
  }
  double M[9], t[3];
  best_affine(f, spec.geometry.dims.data(), M, t);
  set_index_to_world(spec.geometry, M, t, path);
  spec.geometry.frame = AnatomicalFrame::RAS;
  spec.big_endian = h.swap ? !(__BYTE_ORDER__ == __ORDER_BIG_ENDIAN__) : (__BYTE_ORDER__ == __ORDER_BIG_ENDIAN__);
  const double vox = f.vox_offset;
  if (!std::isfinite(vox) || vox < 0 || vox > 9.0e15) fail(path, "vox_offset is invalid");
  const uint64_t header = version == 1 ? 352 : 544;  // the header and the 4 extension bytes
  if (f.single) {
    spec.data_file = path;
    if (vox < double(header) && vox != 0) fail(path, "vox_offset " + std::to_string(vox) + " lies inside the header");
    const uint64_t off = vox == 0 ? header : uint64_t(vox);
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
    if (dot == std::string::npos) fail(path, "a two-file NIfTI header (ni1/ni2) needs a .hdr name");
    img = img.substr(0, dot) + (gz ? ".img.gz" : ".img");
    spec.data_file = img;
    spec.gzip = gz;
    spec.offset = gz ? 0 : uint64_t(vox);
    spec.skip_decoded = gz ? uint64_t(vox) : 0;
  }
  return load_payload(spec, path);
}

}  // namespace optivol
