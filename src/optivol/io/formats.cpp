#include "optivol/io/formats.h"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cmath>

#include "optivol/error.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

namespace {
std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

template <class F>
const F& find_by_extension(const std::vector<F>& formats, const std::string& path, const char* what) {
  const std::string p = lower(path);
  const F* best = nullptr;
  size_t best_len = 0;
  for (const F& f : formats)
    for (const std::string& e : f.extensions)
      if (p.size() > e.size() && p.compare(p.size() - e.size(), e.size(), e) == 0 && e.size() > best_len) {
        best = &f;
        best_len = e.size();
      }
  if (!best) {
    std::string known;
    for (const F& f : formats)
      for (const std::string& e : f.extensions) known += (known.empty() ? "" : ", ") + e;
    fail(path, std::string("unknown ") + what + " format (known extensions: " + known + ")");
  }
  return *best;
}
}  // namespace

FormatRegistry& FormatRegistry::instance() {
  static FormatRegistry* r = [] {
    auto* reg = new FormatRegistry;
    register_core_formats(*reg);
    register_adapter_formats(*reg);
    return reg;
  }();
  return *r;
}

const VolumeFormat& FormatRegistry::volume_format_for(const std::string& path) const {
  return find_by_extension(m_volumes, path, "volume");
}

const ImageFormat& FormatRegistry::image_format_for(const std::string& path) const {
  return find_by_extension(m_images, path, "image");
}

const MeshFormat* FormatRegistry::mesh_format_for(const std::string& path) const {
  const std::string p = lower(path);
  for (const MeshFormat& f : m_meshes)
    for (const std::string& e : f.extensions)
      if (p.size() > e.size() && p.compare(p.size() - e.size(), e.size(), e) == 0 && (!f.accepts || f.accepts(path)))
        return &f;
  return nullptr;
}

bool is_mesh_file(const std::string& path) { return FormatRegistry::instance().mesh_format_for(path) != nullptr; }

const SparseFormat* FormatRegistry::sparse_format_for(const std::string& path) const {
  const std::string p = lower(path);
  for (const SparseFormat& f : m_sparse)
    for (const std::string& e : f.extensions)
      if (p.ends_with(e)) return &f;
  return nullptr;
}

bool is_sparse_file(const std::string& path) { return FormatRegistry::instance().sparse_format_for(path) != nullptr; }

std::shared_ptr<SparseVolume> read_sparse(const std::string& path, const VolumeReadOptions& options) {
  const SparseFormat* f = FormatRegistry::instance().sparse_format_for(path);
  if (!f) fail(path, "not a sparse volume format this build reads (see 'optivol formats')");
  if (!options.series.empty())
    fail(path, "a series was chosen ('" + options.series + "'), but " + f->name + " files hold grids (--field NAME)");
  return f->read(path, options);
}

std::shared_ptr<TetMesh> read_mesh(const std::string& path) {
  const MeshFormat* f = FormatRegistry::instance().mesh_format_for(path);
  if (!f) fail(path, "not a mesh format this build reads (see 'optivol formats')");
  auto m = f->read(path);
  m->finalize();
  return m;
}

std::shared_ptr<Volume> read_volume(const std::string& path, WorldFrame world) {
  VolumeReadOptions o;
  o.world = world;
  return read_volume(path, o);
}

namespace {
std::atomic<double> g_reader_timeout{0};
}
void set_reader_timeout(double seconds, const std::string& where) {
  if (!(seconds >= 0) || !std::isfinite(seconds))
    throw Error(where + ": " + std::to_string(seconds) + " is not a finite number of seconds >= 0 (0: the default)");
  g_reader_timeout = seconds;
}
double reader_timeout() { return g_reader_timeout; }

std::shared_ptr<Volume> read_volume(const std::string& path, const VolumeReadOptions& options) {
  const auto& reg = FormatRegistry::instance();
  const VolumeFormat* f = nullptr;
  if (file_status(path).directory) {
    for (const VolumeFormat& g : reg.volume_formats())
      if (g.reads_folders) f = &g;
    if (!f) fail(path, "is a directory, and no reader in this build reads folders (DICOM series need GDCM)");
  } else {
    f = &reg.volume_format_for(path);
  }
  if (!f->takes_series && !options.series.empty())
    fail(path, "a series was chosen ('" + options.series + "'), but " + f->name + " files hold one volume");
  if (!f->takes_field && !options.field.empty())
    fail(path, "a field was chosen ('" + options.field + "'), but " + f->name + " files hold one scalar");
  std::shared_ptr<Volume> v = f->read_with ? f->read_with(path, options) : f->read(path);
  v->place_in(options.world);
  return v;
}

std::shared_ptr<Volume> read_volume(const std::vector<std::string>& paths, const VolumeReadOptions& options) {
  if (paths.empty()) fail("volume", "no volume file given");
  if (paths.size() == 1) return read_volume(paths.front(), options);
  const VolumeFormat* f = nullptr;
  for (const VolumeFormat& g : FormatRegistry::instance().volume_formats())
    if (g.read_files) f = &g;
  if (!f)
    fail(paths.front(), "is one of a list of volume files; no reader in this build reads lists (DICOM needs GDCM)");
  // Every file of the list is the lists' format's (a scene file or another
  // volume among them is an error naming it).
  for (const std::string& p : paths)
    if (!file_status(p).directory && is_mesh_file(p))
      fail(p, "is a mesh; a list of volume files names the " + f->name + " images of one volume");
  for (const std::string& p : paths) {
    if (file_status(p).directory) continue;
    const VolumeFormat* own = nullptr;
    try {
      own = &FormatRegistry::instance().volume_format_for(p);
    } catch (const Error&) {
      continue;  // no extension known: the list's reader decides (DICOM files often have none)
    }
    if (own != f)
      fail(p, "is a " + own->name + " file; a list of volume files names the " + f->name +
                  " images of one volume (a scene file goes before --volume)");
  }
  if (!f->takes_field && !options.field.empty())
    fail(paths.front(), "a field was chosen ('" + options.field + "'), but " + f->name + " files hold one scalar");
  std::shared_ptr<Volume> v = f->read_files(paths, options);
  v->place_in(options.world);
  return v;
}

void register_core_formats(FormatRegistry& r) {
  r.add(VolumeFormat{"raw",
                     {".json"},
                     "raw samples described by a JSON sidecar {file, dims, spacing, origin, dtype, endian}",
                     read_raw_sidecar});
  r.add(VolumeFormat{"nrrd", {".nrrd", ".nhdr"}, "NRRD, attached or detached header, raw or gzip encoding", read_nrrd});
  r.add(VolumeFormat{"nifti",
                     {".nii", ".nii.gz", ".hdr"},
                     "NIfTI-1 and NIfTI-2 (single file or .hdr/.img pair), RAS affine, scl_slope/inter",
                     read_nifti});
  r.add(VolumeFormat{
      "metaimage", {".mha", ".mhd"}, "MetaImage (ITK), local or detached data, zlib compression", read_metaimage});
  r.add(MeshFormat{"opendx",
                   {".dx"},
                   "OpenDX native file with a tetrahedral field (binary or inline text arrays)",
                   nullptr,
                   read_opendx});
  r.add(MeshFormat{
      "gmsh", {".msh"}, "Gmsh mesh, format 2.2 or 4.1, ASCII or binary, with $NodeData", nullptr, read_gmsh});
  r.add(ImageFormat{"png", {".png"}, "8-bit sRGB-encoded PNG", write_png});
  r.add(ImageFormat{"pfm", {".pfm"}, "linear RGB portable float map", write_pfm, read_pfm});
}

}  // namespace optivol
