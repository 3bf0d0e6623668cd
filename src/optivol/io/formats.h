// The table of file formats (DESIGN.md §4, optional libraries in adapters):
// the core registers its own readers and writers; each adapter target (VTK,
// OpenEXR) registers more. `optivol formats` lists what was built.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "optivol/field/sparse_volume.h"
#include "optivol/field/tet_mesh.h"
#include "optivol/field/volume.h"
#include "optivol/image.h"

namespace optivol {

// How a volume is read: its world frame (field/volume.h); for formats that
// hold several series in one folder (DICOM), which one (empty: the only
// one); for formats with several arrays (VTK's), which array and component:
// "name", "name:N" (component N), "name:x|y|z", "name:magnitude" (empty:
// the point scalars, or the first array).
struct VolumeReadOptions {
  WorldFrame world = WorldFrame::RAS;
  std::string series;
  std::string field;
};

struct VolumeFormat {
  std::string name;
  std::vector<std::string> extensions;  // lower case, with the dot: ".nii.gz"
  std::string description;
  std::function<std::shared_ptr<Volume>(const std::string& path)> read;
  // Formats that take the read options (VolumeReadOptions): DICOM reads a
  // folder of files as one volume and picks one of several series; VTK's
  // formats pick an array or a component (`field`). Null for the others.
  std::function<std::shared_ptr<Volume>(const std::string& path, const VolumeReadOptions& o)> read_with;
  bool reads_folders = false;  // a directory is this format's (DICOM)
  // A list of files as one volume (DICOM: the images of a series); null
  // where a format reads one file.
  std::function<std::shared_ptr<Volume>(const std::vector<std::string>& files, const VolumeReadOptions& o)> read_files;
  // Which options it takes; read_volume refuses the others, naming them.
  bool takes_series = false, takes_field = false;
};

// Unstructured meshes, read into tetrahedra (field/tet_mesh.h).
struct MeshFormat {
  std::string name;
  std::vector<std::string> extensions;
  std::string description;
  // Returns false (without throwing) when the file is not of this format's kind
  // (e.g. a legacy .vtk holding image data), so another table may be tried.
  std::function<bool(const std::string& path)> accepts;
  std::function<std::shared_ptr<TetMesh>(const std::string& path)> read;
};

// Sparse volumes (field/sparse_volume.h: OpenVDB, NanoVDB), read without
// densifying; `field` of the read options names the grid.
struct SparseFormat {
  std::string name;
  std::vector<std::string> extensions;
  std::string description;
  std::function<std::shared_ptr<SparseVolume>(const std::string& path, const VolumeReadOptions& o)> read;
};

struct ImageFormat {
  std::string name;
  std::vector<std::string> extensions;
  std::string description;
  std::function<void(const Image&, const std::string& path)> write;  // writes `path` directly
  std::function<Image(const std::string& path)> read;                // null: write-only
};

class FormatRegistry {
 public:
  static FormatRegistry& instance();
  void add(VolumeFormat f) { m_volumes.push_back(std::move(f)); }
  void add(ImageFormat f) { m_images.push_back(std::move(f)); }
  void add(MeshFormat f) { m_meshes.push_back(std::move(f)); }
  void add(SparseFormat f) { m_sparse.push_back(std::move(f)); }
  const std::vector<SparseFormat>& sparse_formats() const { return m_sparse; }
  // The sparse format for `path` by its extension, or null.
  const SparseFormat* sparse_format_for(const std::string& path) const;
  const std::vector<MeshFormat>& mesh_formats() const { return m_meshes; }
  // The mesh format for `path` if one matches its extension and accepts it.
  const MeshFormat* mesh_format_for(const std::string& path) const;
  const std::vector<VolumeFormat>& volume_formats() const { return m_volumes; }
  const std::vector<ImageFormat>& image_formats() const { return m_images; }
  // By the longest matching extension; throws naming the path when none matches.
  const VolumeFormat& volume_format_for(const std::string& path) const;
  const ImageFormat& image_format_for(const std::string& path) const;

 private:
  std::vector<VolumeFormat> m_volumes;
  std::vector<ImageFormat> m_images;
  std::vector<MeshFormat> m_meshes;
  std::vector<SparseFormat> m_sparse;
};

// Reads any registered volume format, placed in world frame `world`
// (field/volume.h: files that declare anatomy land in RAS by default).
std::shared_ptr<Volume> read_volume(const std::string& path, WorldFrame world = WorldFrame::RAS);
// The same with a series choice; a directory goes to the format that reads
// folders (DICOM, where built).
std::shared_ptr<Volume> read_volume(const std::string& path, const VolumeReadOptions& options);
// Several files as one volume, by the format that reads lists (DICOM: the
// images of one series, in any order); one path is read_volume(path).
std::shared_ptr<Volume> read_volume(const std::vector<std::string>& paths, const VolumeReadOptions& options);
// Reads any registered mesh format (finalized: adjacency built); throws naming
// the path when no mesh format takes it.
std::shared_ptr<TetMesh> read_mesh(const std::string& path);
// True when a registered mesh format takes `path`.
bool is_mesh_file(const std::string& path);
// True when a registered sparse format takes `path` (.vdb, .nvdb where built).
bool is_sparse_file(const std::string& path);
// Reads a sparse volume: options.field picks the grid, options.world index
// places voxel (i, j, k) at (i, j, k); a series is refused.
std::shared_ptr<SparseVolume> read_sparse(const std::string& path, const VolumeReadOptions& options);

// How long a reader that runs a library in a process of its own (DICOM:
// GDCM, io/dicom/worker_process.h) waits for that process's next answer
// before taking it as hung, killing it and failing naming the file.
// 0 (the default): 60 s plus 1 s per MiB of the largest file of the request
// (a large JPEG 2000 decode); the CLI's --reader-timeout sets it. A negative,
// infinite or NaN value throws Error "{where}: ... is not a finite number of
// seconds >= 0", where naming the value's source (e.g. the flag).
void set_reader_timeout(double seconds, const std::string& where);
double reader_timeout();

// Core registrations (formats.cpp) and the adapters' (generated by CMake from
// the adapters that were built).
void register_core_formats(FormatRegistry& r);
void register_adapter_formats(FormatRegistry& r);

// Per-format entry points of the core.
std::shared_ptr<Volume> read_raw_sidecar(const std::string& json_path);
struct ComponentSpec;
// The raw sidecar's declared keys (util/params.h; `optivol help raw`).
const ComponentSpec& raw_params();
std::shared_ptr<Volume> read_nrrd(const std::string& path);
std::shared_ptr<Volume> read_nifti(const std::string& path);
std::shared_ptr<Volume> read_metaimage(const std::string& path);
std::shared_ptr<TetMesh> read_opendx(const std::string& path);
std::shared_ptr<TetMesh> read_gmsh(const std::string& path);
void write_png(const Image& image, const std::string& path);
void write_pfm(const Image& image, const std::string& path);

}  // namespace optivol
