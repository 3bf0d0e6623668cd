#include "optivol/io/payload.h"

#include <zlib.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include "optivol/error.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

StoredType parse_stored_type(const std::string& s, const std::string& where) {
  if (s == "uint8" || s == "uchar" || s == "unsigned char" || s == "uint8_t") return StoredType::U8;
  if (s == "int8" || s == "signed char" || s == "int8_t" || s == "char") return StoredType::I8;
  if (s == "int16" || s == "short" || s == "signed short" || s == "short int" || s == "int16_t") return StoredType::I16;
  if (s == "uint16" || s == "ushort" || s == "unsigned short" || s == "unsigned short int" || s == "uint16_t")
    return StoredType::U16;
  if (s == "int32" || s == "int" || s == "signed int" || s == "int32_t") return StoredType::I32;
  if (s == "uint32" || s == "uint" || s == "unsigned int" || s == "uint32_t") return StoredType::U32;
  if (s == "float32" || s == "float") return StoredType::F32;
  if (s == "float64" || s == "double") return StoredType::F64;
  fail(where, "unsupported sample type '" + s + "'");
}

size_t stored_size(StoredType t) {
  switch (t) {
    case StoredType::U8:
    case StoredType::I8: return 1;
    case StoredType::I16:
    case StoredType::U16: return 2;
    case StoredType::I32:
    case StoredType::U32:
    case StoredType::F32: return 4;
    case StoredType::F64: return 8;
  }
  return 1;
}

struct Inflater::State {
  z_stream z{};
  bool ended = false;
};

Inflater::Inflater(const uint8_t* data, size_t size, std::string source)
    : m_state(std::make_unique<State>()), m_source(std::move(source)) {
  m_state->z.next_in = const_cast<Bytef*>(data);
  m_state->z.avail_in = uInt(size > 0xFFFFFFFFu ? 0xFFFFFFFFu : size);
  if (size > 0xFFFFFFFFu) fail(m_source, "compressed payload over 4 GiB is not supported");
  if (inflateInit2(&m_state->z, 15 + 32) != Z_OK) fail(m_source, "cannot initialise zlib");
}

Inflater::~Inflater() { inflateEnd(&m_state->z); }

void Inflater::read(void* out, size_t n) {
  auto* dst = static_cast<uint8_t*>(out);
  while (n > 0) {
    if (m_state->ended)
      fail(m_source, "compressed data ends after " + std::to_string(m_produced) + " bytes; " + std::to_string(n) +
                         " more expected (truncated file or a header that lies)");
    const uInt chunk = uInt(n > (1u << 30) ? (1u << 30) : n);
    m_state->z.next_out = dst;
    m_state->z.avail_out = chunk;
    const int rc = inflate(&m_state->z, Z_NO_FLUSH);
    const size_t got = chunk - m_state->z.avail_out;
    dst += got;
    n -= got;
    m_produced += got;
    if (rc == Z_STREAM_END) {
      m_state->ended = true;
    } else if (rc == Z_BUF_ERROR && m_state->z.avail_in == 0) {
      m_state->ended = true;  // input exhausted without stream end: truncated
    } else if (rc != Z_OK && rc != Z_BUF_ERROR) {
      fail(m_source, std::string("corrupt compressed data: ") + (m_state->z.msg ? m_state->z.msg : "zlib error"));
    }
  }
}

void Inflater::skip(size_t n) {
  std::vector<uint8_t> tmp(65536);
  while (n > 0) {
    const size_t c = n < tmp.size() ? n : tmp.size();
    read(tmp.data(), c);
    n -= c;
  }
}

namespace {
bool host_big_endian() {
  const uint16_t one = 1;
  uint8_t b;
  std::memcpy(&b, &one, 1);
  return b == 0;
}

void swap_bytes(uint8_t* p, size_t count, size_t size) {
  if (size == 1) return;
  for (size_t i = 0; i < count; ++i, p += size)
    for (size_t a = 0, b = size - 1; a < b; ++a, --b) std::swap(p[a], p[b]);
}

// The kernel type a stored type is kept as (others become float32).
bool native_type(StoredType t, DType& d) {
  switch (t) {
    case StoredType::U8: d = DType::U8; return true;
    case StoredType::I16: d = DType::I16; return true;
    case StoredType::U16: d = DType::U16; return true;
    case StoredType::F32: d = DType::F32; return true;
    default: return false;
  }
}

template <class S>
void convert(const uint8_t* src, float* dst, size_t n, double slope, double intercept) {
  for (size_t i = 0; i < n; ++i) {
    S s;
    std::memcpy(&s, src + i * sizeof(S), sizeof(S));
    dst[i] = float(slope * double(s) + intercept);
  }
}

void to_float(StoredType t, const uint8_t* src, float* dst, size_t n, double slope, double intercept) {
  switch (t) {
    case StoredType::U8: convert<uint8_t>(src, dst, n, slope, intercept); break;
    case StoredType::I8: convert<int8_t>(src, dst, n, slope, intercept); break;
    case StoredType::I16: convert<int16_t>(src, dst, n, slope, intercept); break;
    case StoredType::U16: convert<uint16_t>(src, dst, n, slope, intercept); break;
    case StoredType::I32: convert<int32_t>(src, dst, n, slope, intercept); break;
    case StoredType::U32: convert<uint32_t>(src, dst, n, slope, intercept); break;
    case StoredType::F32: convert<float>(src, dst, n, slope, intercept); break;
    case StoredType::F64: convert<double>(src, dst, n, slope, intercept); break;
  }
}
}  // namespace

std::shared_ptr<Volume> load_payload(const PayloadSpec& spec, const std::string& source) {
  const size_t ssize = stored_size(spec.type);
  // Validate dims against the stored size before touching the data file.
  DType kernel_type = DType::F32;
  const bool identity = spec.slope == 1.0 && spec.intercept == 0.0;
  // A kernel sample type keeps its samples as stored with a rescale (folded
  // into the TF by the renderer), no float copy; other types convert.
  const bool native = native_type(spec.type, kernel_type);
  if (!std::isfinite(spec.slope) || !std::isfinite(spec.intercept)) fail(source, "scale or offset is not finite");
  if (native && spec.slope == 0) fail(source, "the rescale slope is zero");
  const size_t count = validate_geometry(spec.geometry, native ? kernel_type : DType::F32, source);
  size_t bytes = 0;
  if (__builtin_mul_overflow(count, ssize, &bytes)) fail(source, "dims overflow the payload size");

  const std::string data_name = spec.data_file == source ? source : source + " (data file " + spec.data_file + ")";
  const MemoryScope scope(source, "its samples");
  const FileStatus status = file_status(spec.data_file);
  if (status.directory) fail(data_name, "is a directory, not a data file");
  if (!status.exists) fail(data_name, "cannot open: " + status.problem);
  const uint64_t file_size = status.size;
  const bool swap = spec.big_endian != host_big_endian();

  // The payload is read into memory the volume owns (pread, in parallel;
  // huge pages when large), never referenced in a map of the file while the
  // renderer runs: a file truncated or replaced after loading cannot take
  // samples away (no SIGBUS; reading costs the resident size a map would).
  // Only payloads beyond half the machine's memory stay mapped, as they
  // could not be held otherwise (docs/reliability.md says so).
  const uint8_t* raw = nullptr;
  std::shared_ptr<MappedFile> file;
  std::shared_ptr<std::vector<uint8_t, BulkAllocator<uint8_t>>> decoded;
  if (spec.gzip) {
    if (spec.offset > file_size)
      fail(data_name, "payload offset " + std::to_string(spec.offset) + " is beyond the end of the file (" +
                          std::to_string(file_size) + " bytes)");
    std::vector<uint8_t> packed(size_t(file_size - spec.offset));
    read_file_range(spec.data_file, spec.offset, packed.size(), packed.data(), data_name);
    decoded = std::make_shared<std::vector<uint8_t, BulkAllocator<uint8_t>>>(bytes);  // every byte inflated
    Inflater inf(packed.data(), packed.size(), data_name);
    inf.skip(spec.skip_decoded);
    inf.read(decoded->data(), bytes);
    raw = decoded->data();
  } else {
    uint64_t off = spec.data_at_end ? (file_size >= bytes ? file_size - bytes : 0) : spec.offset;
    if (off > file_size || bytes > file_size - off)
      fail(data_name, "the header promises " + std::to_string(bytes) + " bytes of samples at offset " +
                          std::to_string(off) + ", but the file holds only " + std::to_string(file_size) +
                          " bytes (truncated file or a header that lies)");
    if (bytes <= physical_memory_bytes() / 2) {
      decoded = std::make_shared<std::vector<uint8_t, BulkAllocator<uint8_t>>>(bytes);  // every byte read
      read_file_range(spec.data_file, off, bytes, decoded->data(), data_name);
      raw = decoded->data();
    } else {
      file = std::make_shared<MappedFile>(spec.data_file);
      if (file->size() < off + bytes) fail(data_name, "the file shrank while it was opened");
      raw = file->data() + off;
    }
  }

  // A mapped payload (beyond half the machine's memory) is used in place
  // when the samples sit at an offset aligned for their type (an attached
  // header of arbitrary length may leave them unaligned: copy then).
  const bool aligned = reinterpret_cast<uintptr_t>(raw) % ssize == 0;
  auto rescaled = [&](std::shared_ptr<Volume> v) {
    if (!identity) v->set_rescale(spec.slope, spec.intercept);
    return v;
  };
  if (native && !swap && (decoded || aligned)) {
    if (decoded) return rescaled(std::make_shared<Volume>(kernel_type, spec.geometry, raw, decoded, source));
    return rescaled(std::make_shared<Volume>(kernel_type, spec.geometry, raw, file, source));  // memory-mapped
  }
  if (native) {
    auto buf = decoded ? decoded : std::make_shared<std::vector<uint8_t, BulkAllocator<uint8_t>>>(raw, raw + bytes);
    if (swap) swap_bytes(buf->data(), count, ssize);
    return rescaled(std::make_shared<Volume>(kernel_type, spec.geometry, buf->data(), buf, source));
  }
  // Converted to float32 (other stored types, or a scale/offset to apply).
  std::vector<uint8_t> swapped;
  const uint8_t* src = raw;
  if (swap && ssize > 1) {
    swapped.assign(raw, raw + bytes);
    swap_bytes(swapped.data(), count, ssize);
    src = swapped.data();
  }
  auto out = std::make_shared<std::vector<float, BulkAllocator<float>>>(count);  // every sample converted
  to_float(spec.type, src, out->data(), count, spec.slope, spec.intercept);
  const float* p = out->data();
  return std::make_shared<Volume>(DType::F32, spec.geometry, p, out, source);
}

}  // namespace optivol
