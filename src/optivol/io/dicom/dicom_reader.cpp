// DICOM series through GDCM (libgdcm-dev; the adapter is optional at build
// time, like VTK's): a folder of single-frame images or one multi-frame file
// as a volume in DICOM's patient frame (LPS), converted to optivol's world
// like every anatomical file (field/volume.h).
//
// Why GDCM: it is the DICOM library of ITK (GDCMImageIO), VTK's vtkgdcm and
// 3D Slicer's default scalar-volume reader, it decodes the compressed
// transfer syntaxes Debian builds it with (JPEG baseline and lossless,
// JPEG-LS, JPEG 2000, RLE, deflate) behind one gdcm::Image::GetBuffer, and
// its Reader reads a header up to the pixel data, so a folder is scanned
// without decoding it. DCMTK needs a codec registration per syntax and
// vtk-dicom carries VTK's image pipeline.
//
// A list of files (`--volume a.dcm b.dcm ...`, the scene's "volume": [...])
// is read as the folder's series would be, every file a DICOM image.
//
// Geometry, as the standard defines it (PS3.3 C.7.6.2): ImageOrientationPatient
// gives the row and column directions, PixelSpacing the spacing between rows
// (along the column direction) and columns, ImagePositionPatient each
// slice's first pixel. Slices are sorted by their position along the normal
// (row x column); the step between slices is taken from the positions, not
// from SliceThickness or SpacingBetweenSlices, and the third axis is the mean
// step vector, so a tilted-gantry series (positions drifting in the slice
// plane) keeps its shear. Non-uniform or repeated positions are refused.
#include <gdcmAttribute.h>
#include <gdcmDataSet.h>
#include <gdcmDirectory.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmReader.h>
#include <gdcmSequenceOfItems.h>
#include <gdcmTrace.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <mutex>
#include <sstream>
#include <vector>

#include "optivol/bulk_allocator.h"
#include "optivol/error.h"
#include "optivol/io/dicom/dicom_framing.h"
#include "optivol/io/dicom/worker_process.h"
#include "optivol/io/formats.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

namespace {

using Tag = gdcm::Tag;

// The value of a DS/IS attribute with up to n numbers in `ds`, or false.
template <uint16_t G, uint16_t E>
bool numbers(const gdcm::DataSet& ds, double* out, unsigned n) {
  if (!ds.FindDataElement(Tag(G, E)) || ds.GetDataElement(Tag(G, E)).IsEmpty()) return false;
  gdcm::Attribute<G, E> a;
  a.SetFromDataSet(ds);
  if (a.GetNumberOfValues() < n) return false;
  const auto* values = a.GetValues();
  for (unsigned i = 0; i < n; ++i) out[i] = double(values[i]);
  return true;
}

std::string text(const gdcm::DataSet& ds, const Tag& t) {
  if (!ds.FindDataElement(t)) return "";
  const gdcm::ByteValue* bv = ds.GetDataElement(t).GetByteValue();
  if (!bv) return "";
  std::string s(bv->GetPointer(), bv->GetLength());
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  while (!s.empty() && s.front() == ' ') s.erase(s.begin());
  return s;
}

// The first item of sequence t in ds, or null.
const gdcm::DataSet* first_item(const gdcm::DataSet& ds, const Tag& t, size_t index = 1) {
  if (!ds.FindDataElement(t)) return nullptr;
  gdcm::SmartPointer<gdcm::SequenceOfItems> sq = ds.GetDataElement(t).GetValueAsSQ();
  if (!sq || sq->GetNumberOfItems() < index) return nullptr;
  return &sq->GetItem(index).GetNestedDataSet();
}

const Tag kPixelData(0x7fe0, 0x0010), kSeriesUid(0x0020, 0x000e), kSeriesDescription(0x0008, 0x103e),
    kModality(0x0008, 0x0060), kSharedGroups(0x5200, 0x9229), kPerFrameGroups(0x5200, 0x9230),
    kPlanePosition(0x0020, 0x9113), kPlaneOrientation(0x0020, 0x9116), kPixelMeasures(0x0028, 0x9110),
    kValueTransform(0x0028, 0x9145);

// One image file's header: what the volume needs.
struct Slice {
  std::string file, series, description, modality;
  int rows = 0, cols = 0, frames = 1;
  int samples = 1, bits = 0;  // SamplesPerPixel, BitsAllocated (0: not given)
  bool has_geometry = false;
  double ipp[3] = {0, 0, 0}, iop[6] = {1, 0, 0, 0, 1, 0}, spacing[2] = {1, 1};
  double slope = 1, intercept = 0;
  std::vector<std::array<double, 3>> frame_ipp;  // multi-frame: each frame's position
  double along = 0;                              // position along the normal (sorting)
};

// An attribute of a multi-frame file: the shared functional groups' or the
// first frame's (sequence `group`, attribute G,E), else the top level's.
template <uint16_t G, uint16_t E>
bool functional(const gdcm::DataSet& ds, const Tag& group, double* out, unsigned n) {
  for (const Tag& groups : {kSharedGroups, kPerFrameGroups})
    if (const gdcm::DataSet* item = first_item(ds, groups))
      if (const gdcm::DataSet* g = first_item(*item, group))
        if (numbers<G, E>(*g, out, n)) return true;
  return numbers<G, E>(ds, out, n);
}

// GDCM reads `file` itself, or the bytes the virtual file layer holds for it
// (util/mapped_file.h: the fuzz target's series), through a stream.
struct Source {
  std::shared_ptr<const std::string> bytes;
  std::istringstream stream;
  Source(gdcm::Reader& r, const std::string& file) : bytes(memory_file(file)) {
    if (!bytes) {
      r.SetFileName(file.c_str());
      return;
    }
    stream.str(*bytes);
    r.SetStream(stream);
  }
};

// GDCM's reading of one header (in its worker process, below); false when
// `file` is no image GDCM can read.
bool gdcm_header(const std::string& file, Slice& s) {
  gdcm::Reader r;
  const Source src(r, file);
  if (!r.ReadUpToTag(kPixelData)) return false;
  const gdcm::DataSet& ds = r.GetFile().GetDataSet();
  if (!ds.FindDataElement(Tag(0x0028, 0x0010))) return false;  // no image (DICOMDIR, reports)
  s.file = file;
  s.series = text(ds, kSeriesUid);
  s.description = text(ds, kSeriesDescription);
  s.modality = text(ds, kModality);
  double v[6];
  // Counts as ints only when they are whole numbers an int holds (a header
  // may say anything; -1 is refused with the geometry).
  auto count = [](double x) { return x >= 0 && x < 2147483648.0 && x == std::floor(x) ? int(x) : -1; };
  if (numbers<0x0028, 0x0010>(ds, v, 1)) s.rows = count(v[0]);
  if (numbers<0x0028, 0x0011>(ds, v, 1)) s.cols = count(v[0]);
  if (numbers<0x0028, 0x0008>(ds, v, 1)) s.frames = count(v[0]);
  if (numbers<0x0028, 0x0002>(ds, v, 1)) s.samples = count(v[0]);
  if (numbers<0x0028, 0x0100>(ds, v, 1)) s.bits = count(v[0]);
  if (s.frames > 1) {
    // Enhanced multi-frame: orientation, spacing and rescale in the functional
    // groups, each frame's position in its own group.
    bool ok = functional<0x0020, 0x0037>(ds, kPlaneOrientation, s.iop, 6);
    ok &= functional<0x0028, 0x0030>(ds, kPixelMeasures, s.spacing, 2);
    functional<0x0028, 0x1053>(ds, kValueTransform, &s.slope, 1);
    functional<0x0028, 0x1052>(ds, kValueTransform, &s.intercept, 1);
    for (int f = 1; f <= s.frames && ok; ++f) {
      const gdcm::DataSet* item = first_item(ds, kPerFrameGroups, size_t(f));
      const gdcm::DataSet* pos = item ? first_item(*item, kPlanePosition) : nullptr;
      std::array<double, 3> p{};
      if (!pos || !numbers<0x0020, 0x0032>(*pos, p.data(), 3)) {
        ok = false;
        break;
      }
      s.frame_ipp.push_back(p);
    }
    s.has_geometry = ok;
    if (ok) std::copy(s.frame_ipp[0].begin(), s.frame_ipp[0].end(), s.ipp);
  } else {
    s.has_geometry = numbers<0x0020, 0x0032>(ds, s.ipp, 3) && numbers<0x0020, 0x0037>(ds, s.iop, 6);
    numbers<0x0028, 0x0030>(ds, s.spacing, 2);
    numbers<0x0028, 0x1053>(ds, &s.slope, 1);
    numbers<0x0028, 0x1052>(ds, &s.intercept, 1);
  }
  return true;
}

std::string pack(const Slice& s) {
  Pack p;
  p.add(s.file).add(s.series).add(s.description).add(s.modality);
  p.add(s.rows).add(s.cols).add(s.frames).add(s.samples).add(s.bits).add(s.has_geometry);
  p.add(s.ipp).add(s.iop).add(s.spacing).add(s.slope).add(s.intercept);
  p.add(uint64_t(s.frame_ipp.size()));
  for (const auto& f : s.frame_ipp) p.add(f);
  return p.bytes();
}
Slice unpack_slice(const std::string& bytes) {
  Slice s;
  Unpack u(bytes);
  u.get(s.file).get(s.series).get(s.description).get(s.modality);
  u.get(s.rows).get(s.cols).get(s.frames).get(s.samples).get(s.bits).get(s.has_geometry);
  u.get(s.ipp).get(s.iop).get(s.spacing).get(s.slope).get(s.intercept);
  uint64_t n = 0;
  u.get(n);
  s.frame_ipp.resize(size_t(std::min<uint64_t>(n, bytes.size() / 24)));
  for (auto& f : s.frame_ipp) u.get(f);
  return s;
}

// What reading a file's header gave: an image's slice, or why not ("" when
// it is simply not a DICOM image GDCM can read).
struct Header {
  bool image = false;
  Slice slice;
  std::string why;
};

struct Normal {
  double x, y, z;
};
Normal cross(const double a[3], const double b[3]) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// Decoded samples of one file (all its frames), as GDCM gives them.
struct Pixels {
  gdcm::PixelFormat format;
  std::string bytes;
};
// GDCM's decoding of one file (in its worker process, below).
Pixels decode(const std::string& file, const std::string& source) {
  gdcm::ImageReader r;
  const Source src(r, file);
  if (!r.Read()) fail(source, "GDCM cannot read the image in " + file);
  const gdcm::Image& img = r.GetImage();
  Pixels p;
  p.format = img.GetPixelFormat();
  if (p.format.GetSamplesPerPixel() != 1)
    fail(source, file + " has " + std::to_string(p.format.GetSamplesPerPixel()) +
                     " samples per pixel; optivol reads grey-scale (MONOCHROME) images");
  p.bytes.resize(img.GetBufferLength());
  if (!img.GetBuffer(p.bytes.data()))
    fail(source, "GDCM cannot decode the pixel data of " + file + " (transfer syntax " +
                     std::string(gdcm::TransferSyntax::GetTSString(img.GetTransferSyntax())) + ")");
  return p;
}

// GDCM's process (worker_process.h): one for the program, forked at the
// first DICOM read and again after GDCM has ended one. A request names
// files (with their bytes when they are the virtual file layer's, which the
// worker does not share once forked): 'H' reads their headers (a record 'H'
// with the slice, or 'X', each), 'D' decodes them (a record 'F' with the
// pixel format and 'P' with the samples each, or 'E' with the error).
std::string request_for(const std::vector<std::string>& files, const std::string& source = "") {
  Pack p;
  p.add(uint64_t(files.size())).add(source);
  for (const std::string& f : files) {
    const auto bytes = memory_file(f);
    p.add(f).add(uint8_t(bytes != nullptr));
    if (bytes) p.add(*bytes);
  }
  return p.bytes();
}

void serve_gdcm(WorkerProcess& w, char type, const std::string& request) {
  Unpack u(request);
  uint64_t n = 0;
  std::string source;
  u.get(n).get(source);
  for (uint64_t i = 0; i < n; ++i) {
    std::string file, bytes;
    uint8_t in_memory = 0;
    u.get(file).get(in_memory);
    clear_memory_files();
    if (in_memory) {
      u.get(bytes);
      set_memory_file(file, std::move(bytes));
    }
    if (type == 'H') {
      Slice s;
      bool image = false;
      try {
        image = gdcm_header(file, s);
      } catch (const std::exception&) {
        image = false;  // GDCM threw: not an image it can read
      }
      w.put(image ? 'H' : 'X', image ? pack(s) : std::string());
      continue;
    }
    Pixels p;
    try {
      p = decode(file, source);
    } catch (const Error& e) {
      w.put('E', e.what());
      break;
    } catch (const std::exception& e) {
      try {
        fail(file, std::string("GDCM cannot decode it: ") + e.what());
      } catch (const Error& f) {
        w.put('E', f.what());
      }
      break;
    }
    const gdcm::PixelFormat& pf = p.format;
    Pack head;
    head.add(uint16_t(pf.GetSamplesPerPixel())).add(uint16_t(pf.GetBitsAllocated()));
    head.add(uint16_t(pf.GetBitsStored())).add(uint16_t(pf.GetHighBit())).add(uint16_t(pf.GetPixelRepresentation()));
    w.put('F', head.bytes());
    w.put('P', p.bytes);
  }
  clear_memory_files();
}

// How long GDCM's process may go without answering a request for `files`
// (each file's answer resets it) before it is taken as hung: the CLI's
// --reader-timeout, else 60 s plus 1 s per MiB of the largest file (room
// for a large JPEG 2000 decode on a slow machine; io/formats.h).
double silence_limit(const std::vector<std::string>& files) {
  if (reader_timeout() > 0) return reader_timeout();
  uint64_t largest = 0;
  for (const std::string& f : files) largest = std::max(largest, file_status(f).size);
  return 60.0 + double(largest) / double(1 << 20);
}

std::mutex g_gdcm_mutex;  // one request at a time
WorkerProcess& gdcm_worker() {
  static WorkerProcess w(serve_gdcm);
  return w;
}

// How the worker ended, for an error naming the file it was reading.
std::string worker_death(const WorkerProcess& w, const char* doing) {
  const std::string line = w.last_stderr_line();
  return "GDCM " + w.failure() + " while " + doing + " it" + (line.empty() ? "" : " (" + line + ")");
}

// The headers of `files`: optivol's framing check first (dicom_framing.h:
// lengths past the end, a lying file meta information), then GDCM's parse
// in its process; should GDCM abort or crash on one, that file's header
// says so and a new process goes on with the files after it.
std::vector<Header> read_headers(const std::vector<std::string>& files) {
  std::vector<Header> out(files.size());
  std::vector<size_t> todo;
  for (size_t i = 0; i < files.size(); ++i) {
    const std::string why = dicom_framing_problem(files[i]);
    if (why.empty())
      todo.push_back(i);
    else
      out[i].why = "a malformed DICOM file: " + why;
  }
  const std::lock_guard<std::mutex> lock(g_gdcm_mutex);
  WorkerProcess& w = gdcm_worker();
  size_t next = 0;
  while (next < todo.size()) {
    std::vector<std::string> batch;
    for (size_t k = next; k < todo.size(); ++k) batch.push_back(files[todo[k]]);
    w.request('H', request_for(batch), silence_limit(batch));
    char type = 0;
    std::string bytes;
    while (w.next(type, bytes)) {
      if (next == todo.size()) continue;  // (more records than files: ignored)
      Header& h = out[todo[next++]];
      if (type == 'H') {
        h.image = true;
        h.slice = unpack_slice(bytes);
      }
    }
    // A file GDCM aborts or crashes on is not an image it can read (a
    // folder's other files go on); one it hangs on fails the read: its
    // header is not known to be anything else.
    if (w.hung() && next < todo.size()) fail(files[todo[next]], worker_death(w, "reading"));
    if (w.failed() && next < todo.size()) out[todo[next++]].why = worker_death(w, "reading");
  }
  return out;
}

// The samples of `files`, decoded by GDCM in its process: GDCM's errors come
// back as optivol's; should GDCM abort or crash, the error names the file it
// was decoding.
std::vector<Pixels> decode_all(const std::vector<std::string>& files, const std::string& source) {
  const std::lock_guard<std::mutex> lock(g_gdcm_mutex);
  WorkerProcess& w = gdcm_worker();
  w.request('D', request_for(files, source), silence_limit(files));
  std::vector<Pixels> out;
  out.reserve(files.size());
  std::string error;
  char type = 0;
  std::string bytes;
  Pixels p;
  while (w.next(type, bytes)) {
    if (type == 'E') {
      error = bytes;
    } else if (type == 'F') {
      uint16_t v[5] = {1, 8, 8, 7, 0};
      Unpack u(bytes);
      for (uint16_t& x : v) u.get(x);
      p.format = gdcm::PixelFormat(v[0], v[1], v[2], v[3], v[4]);
    } else if (type == 'P') {
      p.bytes = std::move(bytes);
      out.push_back(std::move(p));
      p = Pixels{};
    }
  }
  if (!error.empty()) throw Error(error);  // GDCM's refusal, as decode() worded it
  if (w.failed()) fail(files[std::min(out.size(), files.size() - 1)], worker_death(w, "decoding"));
  if (out.size() != files.size())
    fail(source,
         "GDCM's process gave " + std::to_string(out.size()) + " of " + std::to_string(files.size()) + " images");
  return out;
}

template <class T>
float sample_as_float(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return float(v);
}

std::shared_ptr<Volume> read_series_files(const std::string& source, std::vector<Slice> slices) {
  const Slice& s0 = slices.front();
  if (s0.rows < 1 || s0.cols < 1) fail(source, s0.file + " has no rows or columns");
  // What GDCM would decode, refused from the header before it allocates a
  // buffer for it: colour, and sample sizes optivol does not read.
  for (const Slice& s : slices) {
    if (s.samples != 1)
      fail(s.file,
           "has " + std::to_string(s.samples) + " samples per pixel; optivol reads grey-scale (MONOCHROME) images");
    if (s.bits != 8 && s.bits != 16 && s.bits != 32 && s.bits != 64)
      fail(s.file, "has BitsAllocated " + std::to_string(s.bits) + "; optivol reads 8, 16, 32 or 64 bits a sample");
  }
  const bool multi = slices.size() == 1 && s0.frames > 1;
  if (!multi)
    for (const Slice& s : slices)
      if (s.frames > 1)
        fail(source, "the series mixes multi-frame files (" + s.file + ") with others; optivol reads one or the other");
  for (const Slice& s : slices) {
    if (!s.has_geometry)
      fail(source, s.file + " has no ImagePositionPatient / ImageOrientationPatient (not a cross-sectional image)");
    if (s.rows != s0.rows || s.cols != s0.cols)
      fail(source, s.file + " is " + std::to_string(s.cols) + " x " + std::to_string(s.rows) + ", " + s0.file + " " +
                       std::to_string(s0.cols) + " x " + std::to_string(s0.rows) + ": slices must agree");
    for (int k = 0; k < 6; ++k)
      if (std::fabs(s.iop[k] - s0.iop[k]) > 1e-4)
        fail(source, s.file + " has another ImageOrientationPatient than " + s0.file);
    for (int k = 0; k < 2; ++k)
      if (std::fabs(s.spacing[k] - s0.spacing[k]) > 1e-4 * s0.spacing[k])
        fail(source, s.file + " has another PixelSpacing than " + s0.file);
  }
  const double* row = s0.iop;
  const double* col = s0.iop + 3;
  const Normal n = cross(row, col);
  // The slices' (or frames') positions, sorted along the normal.
  std::vector<std::array<double, 3>> pos;
  std::vector<size_t> order;
  if (multi) {
    pos = s0.frame_ipp;
  } else {
    for (const Slice& s : slices) pos.push_back({s.ipp[0], s.ipp[1], s.ipp[2]});
  }
  const size_t nz = pos.size();
  if (nz < 2) fail(source, "the series has one slice; a volume needs at least 2");
  std::vector<double> along(nz);
  for (size_t i = 0; i < nz; ++i) along[i] = pos[i][0] * n.x + pos[i][1] * n.y + pos[i][2] * n.z;
  order.resize(nz);
  for (size_t i = 0; i < nz; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return along[a] < along[b]; });
  const double total = along[order.back()] - along[order.front()];
  if (!(total > 0)) fail(source, "all slices lie at one position along the slice normal");
  // Every gap within 1 % of the median (a missing slice, a repeated position
  // or a second acquisition in the series shows as a gap off it).
  std::vector<double> gaps(nz - 1);
  for (size_t i = 1; i < nz; ++i) gaps[i - 1] = along[order[i]] - along[order[i - 1]];
  std::vector<double> sorted = gaps;
  std::nth_element(sorted.begin(), sorted.begin() + ptrdiff_t(sorted.size() / 2), sorted.end());
  const double median = sorted[sorted.size() / 2];
  for (size_t i = 1; i < nz; ++i) {
    const double g = gaps[i - 1];
    if (!(std::fabs(g - median) <= 0.01 * median)) {
      const std::string a = multi ? "frame " + std::to_string(order[i - 1] + 1) : slices[order[i - 1]].file;
      const std::string b = multi ? "frame " + std::to_string(order[i] + 1) : slices[order[i]].file;
      fail(source, "slice spacing is not uniform: " + a + " and " + b + " are " + std::to_string(g) +
                       " mm apart along the normal, the other slices " + std::to_string(median) + " mm" +
                       (g < 0.01 * median ? " (a repeated position: several acquisitions in one series?)"
                                          : " (a missing slice?)"));
    }
  }
  // Index-to-world (LPS): i along the row direction at the column spacing
  // (PixelSpacing[1]), j along the column direction at the row spacing
  // (PixelSpacing[0]), k the mean step between sorted slices.
  const auto& first = pos[order.front()];
  const auto& last = pos[order.back()];
  double M[9], t[3];
  for (int r = 0; r < 3; ++r) {
    M[3 * r + 0] = row[r] * s0.spacing[1];
    M[3 * r + 1] = col[r] * s0.spacing[0];
    M[3 * r + 2] = (last[size_t(r)] - first[size_t(r)]) / double(nz - 1);
    t[r] = first[size_t(r)];
  }
  GridGeometry g;
  g.dims = {int64_t(s0.cols), int64_t(s0.rows), int64_t(nz)};
  set_index_to_world(g, M, t, source);
  g.frame = AnatomicalFrame::LPS;
  const size_t n_slice = size_t(s0.cols) * size_t(s0.rows);
  const size_t count = validate_geometry(g, DType::F32, source);

  // The samples, slice by slice in sorted order. Kept as stored (uint8,
  // int16, uint16) with one rescale when every slice shares it; otherwise
  // float32 values (slope * stored + intercept per slice).
  bool same_rescale = true;
  for (const Slice& s : slices) same_rescale &= s.slope == s0.slope && s.intercept == s0.intercept;
  std::vector<std::string> to_decode;
  if (multi) {
    to_decode.push_back(s0.file);
  } else {
    for (size_t i = 0; i < nz; ++i) to_decode.push_back(slices[order[i]].file);
  }
  const std::vector<Pixels> decoded = decode_all(to_decode, source);
  const gdcm::PixelFormat pf = decoded.front().format;
  const auto st = pf.GetScalarType();
  for (const Pixels& p : decoded)
    if (p.format.GetScalarType() != st) fail(source, "the slices have different pixel formats");
  const size_t bpp = pf.GetPixelSize();
  const size_t file_samples = multi ? n_slice * nz : n_slice;
  for (const Pixels& p : decoded)
    if (p.bytes.size() < file_samples * bpp) fail(source, "a slice holds fewer pixels than Rows x Columns");
  // The stored byte of sample (slice z, index i in the slice).
  auto at = [&](size_t z, size_t i) -> const char* {
    return multi ? decoded[0].bytes.data() + (order[z] * n_slice + i) * bpp : decoded[z].bytes.data() + i * bpp;
  };
  DType dtype = DType::F32;
  if (same_rescale && st == gdcm::PixelFormat::UINT8) dtype = DType::U8;
  if (same_rescale && st == gdcm::PixelFormat::INT16) dtype = DType::I16;
  if (same_rescale && st == gdcm::PixelFormat::UINT16) dtype = DType::U16;
  using Buffer = std::vector<uint8_t, BulkAllocator<uint8_t>>;
  const MemoryScope scope(source, "its samples");
  auto buf = std::make_shared<Buffer>(count * dtype_size(dtype));
  if (dtype != DType::F32) {
    for (size_t z = 0; z < nz; ++z) std::memcpy(buf->data() + z * n_slice * bpp, at(z, 0), n_slice * bpp);
  } else {
    float* out = reinterpret_cast<float*>(buf->data());
    for (size_t z = 0; z < nz; ++z) {
      const Slice& s = multi ? s0 : slices[order[z]];
      for (size_t i = 0; i < n_slice; ++i) {
        const char* p = at(z, i);
        float v;
        switch (st) {
          case gdcm::PixelFormat::UINT8: v = sample_as_float<uint8_t>(p); break;
          case gdcm::PixelFormat::INT8: v = sample_as_float<int8_t>(p); break;
          case gdcm::PixelFormat::UINT16: v = sample_as_float<uint16_t>(p); break;
          case gdcm::PixelFormat::INT16: v = sample_as_float<int16_t>(p); break;
          case gdcm::PixelFormat::UINT32: v = sample_as_float<uint32_t>(p); break;
          case gdcm::PixelFormat::INT32: v = sample_as_float<int32_t>(p); break;
          case gdcm::PixelFormat::FLOAT32: v = sample_as_float<float>(p); break;
          case gdcm::PixelFormat::FLOAT64: v = sample_as_float<double>(p); break;
          default: fail(source, std::string("pixel format ") + pf.GetScalarTypeAsString() + " is not supported");
        }
        out[z * n_slice + i] = float(s.slope * double(v) + s.intercept);
      }
    }
  }
  auto vol = std::make_shared<Volume>(dtype, g, buf->data(), buf, source);
  if (dtype != DType::F32 && (s0.slope != 1 || s0.intercept != 0)) vol->set_rescale(s0.slope, s0.intercept);
  return vol;
}

std::string series_list(const std::map<std::string, std::vector<Slice>>& by_series) {
  std::string out;
  for (const auto& [uid, v] : by_series) {
    const Slice& s = v.front();
    out += "\n  " + (uid.empty() ? std::string("(no SeriesInstanceUID)") : uid) + "  " + s.modality + " " +
           std::to_string(s.cols) + " x " + std::to_string(s.rows) + " x " +
           std::to_string(v.size() == 1 ? s.frames : int(v.size())) +
           (s.description.empty() ? "" : "  \"" + s.description + "\"");
  }
  return out;
}

// A folder (or the folder of one single-frame file): its image files grouped
// by SeriesInstanceUID; one series is read, the only one or the chosen one.
std::shared_ptr<Volume> read_dicom(const std::string& path, const std::string& series) {
  const FileStatus status = file_status(path);
  const bool is_dir = status.directory;
  std::vector<std::string> files;
  Slice given;
  if (is_dir) {
    gdcm::Directory d;
    d.Load(path, false);
    files = d.GetFilenames();
    std::sort(files.begin(), files.end());
  } else {
    if (!status.exists) fail(path, "cannot open: no such file");
    Header h = std::move(read_headers({path}).front());
    if (!h.image) fail(path, h.why.empty() ? "not a DICOM image that GDCM can read" : h.why);
    given = std::move(h.slice);
    if (given.frames > 1 && series.empty()) return read_series_files(path, {given});
    // One slice of a series: the series it belongs to, from its folder.
    const std::string parent = std::filesystem::path(path).parent_path().string();
    gdcm::Directory d;
    d.Load(parent.empty() ? "." : parent, false);
    files = d.GetFilenames();
    std::sort(files.begin(), files.end());
  }
  std::map<std::string, std::vector<Slice>> by_series;
  std::string skipped;  // the first file refused for cause, named when nothing is read
  std::vector<Header> headers = read_headers(files);
  for (size_t i = 0; i < files.size(); ++i) {
    if (headers[i].image)
      by_series[headers[i].slice.series].push_back(std::move(headers[i].slice));
    else if (skipped.empty() && !headers[i].why.empty())
      skipped = " (" + files[i] + ": " + headers[i].why + ")";
  }
  if (by_series.empty()) fail(path, "holds no DICOM image that GDCM can read" + skipped);
  std::string uid = series;
  if (uid.empty()) {
    if (!is_dir) {
      uid = given.series;
    } else if (by_series.size() > 1) {
      fail(path, "holds " + std::to_string(by_series.size()) +
                     " series; choose one with --series UID (scene key 'series'):" + series_list(by_series));
    } else {
      uid = by_series.begin()->first;
    }
  }
  auto it = by_series.find(uid);
  if (it == by_series.end()) fail(path, "has no series '" + uid + "'; it holds:" + series_list(by_series));
  return read_series_files(path, std::move(it->second));
}

// A list of files (a shell glob, or the scene's array): their images
// grouped by SeriesInstanceUID as a folder's are, each file that is not a
// DICOM image an error naming it (a folder may hold other files; a list
// names what it means).
std::shared_ptr<Volume> read_dicom_files(const std::vector<std::string>& files, const std::string& series) {
  const std::string source = files.front() + " (and " + std::to_string(files.size() - 1) + " more files)";
  std::map<std::string, std::vector<Slice>> by_series;
  for (const std::string& f : files) {
    const FileStatus st = file_status(f);
    if (st.directory)
      fail(f, "is a folder: a list of volume files names the DICOM images of one series (or give the folder alone)");
    if (!st.exists) fail(f, "cannot open: no such file");
  }
  std::vector<Header> headers = read_headers(files);
  for (size_t i = 0; i < files.size(); ++i) {
    Header& h = headers[i];
    if (!h.image)
      fail(files[i],
           h.why.empty() ? "not a DICOM image that GDCM can read (a list of files is one DICOM series)" : h.why);
    by_series[h.slice.series].push_back(std::move(h.slice));
  }
  std::string uid = series;
  if (uid.empty()) {
    if (by_series.size() > 1)
      fail(source, "hold " + std::to_string(by_series.size()) +
                       " series; choose one with --series UID (scene key 'series'):" + series_list(by_series));
    uid = by_series.begin()->first;
  }
  auto it = by_series.find(uid);
  if (it == by_series.end()) fail(source, "have no series '" + uid + "'; they hold:" + series_list(by_series));
  std::vector<Slice>& slices = it->second;
  if (slices.size() == 1 && slices.front().frames > 1) return read_series_files(slices.front().file, slices);
  // The same file twice would read as a repeated position: say what it is.
  std::sort(slices.begin(), slices.end(), [](const Slice& a, const Slice& b) { return a.file < b.file; });
  for (size_t i = 1; i < slices.size(); ++i)
    if (slices[i].file == slices[i - 1].file) fail(slices[i].file, "is listed twice");
  return read_series_files(source, std::move(slices));
}

}  // namespace

void register_dicom_formats(FormatRegistry& r) {
  // GDCM's own warnings (e.g. on a rescale in an MR image) go to stderr
  // otherwise; optivol's errors say what went wrong.
  gdcm::Trace::WarningOff();
  VolumeFormat f;
  f.name = "dicom";
  f.extensions = {".dcm", ".dicom"};
  f.description = "DICOM through GDCM: a folder's series (or a slice's), multi-frame files, compressed syntaxes";
  f.read = [](const std::string& p) { return read_dicom(p, ""); };
  f.read_with = [](const std::string& p, const VolumeReadOptions& o) { return read_dicom(p, o.series); };
  f.read_files = [](const std::vector<std::string>& files, const VolumeReadOptions& o) {
    return read_dicom_files(files, o.series);
  };
  f.reads_folders = true;
  f.takes_series = true;
  r.add(std::move(f));
}

}  // namespace optivol
