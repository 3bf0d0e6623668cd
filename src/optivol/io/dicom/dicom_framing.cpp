// DICOM framing check (dicom_framing.h). The walk follows PS3.5:
//  - §7.1.2 explicit VR: tag, two VR letters, then a 16-bit length, or two
//    reserved bytes and a 32-bit length for OB OD OF OL OV OW SQ SV UC UN UR
//    UT UV; §7.1.3 implicit VR: tag and a 32-bit length;
//  - §7.5: a sequence (SQ, or UN/implicit of undefined length) holds items
//    (FFFE,E000), each a nested data set of a given length or up to an item
//    delimiter (FFFE,E00D); an undefined-length sequence ends at (FFFE,E0DD);
//    a UN sequence's items are implicit VR little endian (§6.2.2);
//  - A.4: undefined-length pixel data (7FE0,0010) holds fragments, items of
//    given lengths whose bytes are compressed data, not elements;
//  - §7.3 byte order, from the transfer syntax UID (0002,0010) of the file
//    meta information (group 0002, always explicit VR little endian after
//    the 128-byte preamble and "DICM"); a file without it is guessed as
//    GDCM's FileMetaInformation::ReadCompat guesses (explicit when the first
//    element carries VR letters, big endian for ACR-NEMA's group 0x0800).
// Where GDCM itself is lenient (an explicit-VR file switching to implicit,
// an element running past its item, stray delimiters), so is the walk: it
// refuses only what would make GDCM allocate past the file or abort.
#include "optivol/io/dicom/dicom_framing.h"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "optivol/bulk_allocator.h"
#include "optivol/util/mapped_file.h"

namespace optivol {

namespace {

// The bytes of a file, read through a window (one pread per 64 KiB), or a
// memory file's / an inflated data set's string.
class Bytes {
 public:
  explicit Bytes(std::shared_ptr<const std::string> s) : m_memory(std::move(s)), m_size(m_memory->size()) {}
  Bytes(int fd, uint64_t size) : m_fd(fd), m_size(size) {}
  uint64_t size() const { return m_size; }
  // Bytes [at, at + n), false when the file holds fewer. Small reads (element
  // headers) go through the window, larger ones (a deflated data set) to the file.
  bool read(uint64_t at, size_t n, uint8_t* out) {
    if (at > m_size || n > m_size - at) return false;
    if (m_memory) {
      std::memcpy(out, m_memory->data() + at, n);
      return true;
    }
    if (n > kSmall) return pread_all(at, n, out) == n;
    if (at < m_window_at || at + n > m_window_at + m_window.size()) {
      m_window.resize(size_t(std::min<uint64_t>(kWindow, m_size - at)));
      m_window.resize(pread_all(at, m_window.size(), m_window.data()));
      m_window_at = at;
      if (m_window.size() < n) return false;  // shorter than it said (truncated meanwhile)
    }
    std::memcpy(out, m_window.data() + (at - m_window_at), n);
    return true;
  }

 private:
  static constexpr size_t kWindow = size_t(64) << 10, kSmall = 64;
  size_t pread_all(uint64_t at, size_t n, uint8_t* out) const {
    size_t got = 0;
    while (got < n) {
      const ssize_t r = ::pread(m_fd, out + got, n - got, off_t(at + got));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) break;
      got += size_t(r);
    }
    return got;
  }
  std::shared_ptr<const std::string> m_memory;
  int m_fd = -1;
  uint64_t m_size = 0;
  std::vector<uint8_t> m_window;
  uint64_t m_window_at = 0;
};

struct Syntax {
  bool explicit_vr = true;
  bool big_endian = false;
};

constexpr uint32_t kUndefined = 0xffffffffu;
constexpr size_t kMaxDepth = 32;  // nested sequences (GDCM recurses per level)

bool is_vr(const uint8_t* c) {
  static constexpr const char* kVrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FD", "FL", "IS", "LO", "LT",
                                         "OB", "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ", "SS", "ST",
                                         "SV", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
  for (const char* v : kVrs)
    if (c[0] == uint8_t(v[0]) && c[1] == uint8_t(v[1])) return true;
  return false;
}
bool vr_is(const uint8_t* c, const char* v) { return c[0] == uint8_t(v[0]) && c[1] == uint8_t(v[1]); }
bool long_length(const uint8_t* c) {
  for (const char* v : {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC", "UN", "UR", "UT", "UV"})
    if (vr_is(c, v)) return true;
  return false;
}

uint16_t u16(const uint8_t* p, bool big) { return big ? uint16_t(p[0] << 8 | p[1]) : uint16_t(p[1] << 8 | p[0]); }
uint32_t u32(const uint8_t* p, bool big) {
  return big ? uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3]
             : uint32_t(p[3]) << 24 | uint32_t(p[2]) << 16 | uint32_t(p[1]) << 8 | p[0];
}

std::string hex4(uint16_t v) {
  static const char* d = "0123456789ABCDEF";
  return {d[v >> 12], d[(v >> 8) & 15], d[(v >> 4) & 15], d[v & 15]};
}

struct Element {
  uint16_t group = 0, element = 0;
  uint8_t vr[2] = {0, 0};  // {0, 0}: implicit
  uint32_t length = 0;
  unsigned header = 8;
  std::string name() const {
    std::string n(1, '(');  // appended, not concatenated: GCC 12's -Wrestrict misfires on "(" + s
    n += hex4(group);
    n += ',';
    n += hex4(element);
    n += ')';
    return n;
  }
  bool is(uint16_t g, uint16_t e) const { return group == g && element == e; }
};

class Walk {
 public:
  Walk(Bytes& bytes, std::string where) : m_bytes(bytes), m_where(std::move(where)) {}

  // The element header at `at` in syntax s, or a problem.
  bool header(uint64_t at, Syntax s, Element& e) {
    uint8_t b[12];
    if (!m_bytes.read(at, 8, b)) return problem("ends inside a data element's header at byte " + pos(at));
    e.group = u16(b, s.big_endian);
    e.element = u16(b + 2, s.big_endian);
    e.vr[0] = e.vr[1] = 0;
    e.header = 8;
    if (e.group == 0xfffe || !s.explicit_vr || !is_vr(b + 4)) {
      // Items and delimiters carry no VR in either syntax; an explicit-VR
      // data set whose element has no VR letters is read as implicit, as
      // GDCM falls back to.
      e.length = u32(b + 4, s.big_endian);
      return true;
    }
    e.vr[0] = b[4];
    e.vr[1] = b[5];
    if (!long_length(b + 4)) {
      e.length = u16(b + 6, s.big_endian);
      return true;
    }
    if (!m_bytes.read(at, 12, b)) return problem("ends inside " + e.name() + "'s header at byte " + pos(at));
    e.length = u32(b + 8, s.big_endian);
    e.header = 12;
    return true;
  }

  // The value of `e` at `at` fits in the bytes left.
  bool fits(uint64_t at, const Element& e) {
    const uint64_t left = m_bytes.size() - std::min<uint64_t>(m_bytes.size(), at + e.header);
    if (e.length <= left) return true;
    return problem(e.name() + " at byte " + pos(at) + " claims " + std::to_string(e.length) + " bytes; " +
                   std::to_string(left) + " are left");
  }

  // The file meta information (group 0002) from `at`; `at` moves past it
  // and the transfer syntax UID is kept.
  bool meta(uint64_t& at) {
    for (;;) {
      // GDCM reads the next tag before it knows the group has ended, and
      // asserts when the file ends there: a data set must follow.
      uint8_t g[4];
      if (!m_bytes.read(at, 4, g))
        return problem("ends at byte " + pos(at) + ", inside or right after the file meta information: no data set");
      if (u16(g, false) != 0x0002) return true;
      Element e;
      if (!header(at, Syntax{}, e)) return false;
      if (e.length == kUndefined || vr_is(e.vr, "SQ"))
        return problem(e.name() + " at byte " + pos(at) + " in the file meta information has " +
                       (e.length == kUndefined ? "an undefined length" : "VR SQ") + " (it must hold a value)");
      if (!fits(at, e)) return false;
      if (e.is(0x0002, 0x0010) && e.length <= 64 && !m_have_transfer_syntax) {
        // As GDCM reads it: the first one (its data set keeps the first of
        // a tag), up to a NUL (it compares the value as a C string).
        std::string ts(e.length, '\0');
        for (uint32_t i = 0; i < e.length; ++i) m_bytes.read(at + e.header + i, 1, reinterpret_cast<uint8_t*>(&ts[i]));
        ts = ts.c_str();
        while (!ts.empty() && ts.back() == ' ') ts.pop_back();
        m_transfer_syntax = ts;
        m_have_transfer_syntax = true;
      }
      at += e.header + e.length;
    }
  }

  // The data set from `at` to the end, nested sequences and fragments
  // followed, every defined length checked against the bytes left.
  bool data_set(uint64_t at, Syntax top) {
    enum class Kind { DataSet, Items, Fragments };
    struct Level {
      Kind kind;
      uint64_t end;  // kNoEnd: up to its delimiter
      Syntax syntax;
    };
    constexpr uint64_t kNoEnd = ~uint64_t(0);
    std::vector<Level> stack{{Kind::DataSet, kNoEnd, top}};
    const uint64_t size = m_bytes.size();
    for (;;) {
      // Items of a given length end where they said (an element that ran
      // past the end is GDCM's to judge; the bytes are within the file).
      while (stack.size() > 1 && stack.back().end != kNoEnd && at >= stack.back().end) stack.pop_back();
      if (at == size) {
        if (stack.size() > 1)
          return problem("ends inside a sequence or encapsulated pixel data (no delimiter before the end)");
        return true;
      }
      if (size - at < 8 && stack.size() == 1) {
        // Trailing zero padding after the last element is tolerated.
        uint8_t rest[8];
        m_bytes.read(at, size_t(size - at), rest);
        bool zeros = true;
        for (uint64_t i = 0; i < size - at; ++i) zeros &= rest[i] == 0;
        if (zeros) return true;
      }
      const Level level = stack.back();
      Element e;
      if (!header(at, level.syntax, e)) return false;
      const bool undefined = e.length == kUndefined;
      if (e.is(0xfffe, 0xe000)) {  // an item
        if (level.kind == Kind::Fragments) {
          if (undefined) return problem("a pixel data fragment at byte " + pos(at) + " has an undefined length");
          if (!fits(at, e)) return false;
          at += e.header + e.length;
          continue;
        }
        if (level.kind == Kind::DataSet) return problem("an item (FFFE,E000) outside a sequence at byte " + pos(at));
        if (!undefined && !fits(at, e)) return false;
        stack.push_back({Kind::DataSet, undefined ? kNoEnd : at + e.header + e.length, level.syntax});
        at += e.header;
        continue;
      }
      if ((e.is(0xfffe, 0xe00d) || e.is(0xfffe, 0xe0dd)) && e.length != 0)
        // PS3.5 7.5: a delimiter's length is 0; GDCM reads one of
        // fragments as that many bytes (512 MiB in a fuzz finding).
        return problem(e.name() + " at byte " + pos(at) + " is a delimiter of length " + std::to_string(e.length) +
                       " (it must be 0)");
      if (e.is(0xfffe, 0xe00d)) {  // item delimiter
        if (stack.size() > 1 && level.kind == Kind::DataSet && level.end == kNoEnd) stack.pop_back();
        at += e.header;
        continue;
      }
      if (e.is(0xfffe, 0xe0dd)) {  // sequence delimiter
        if (level.kind != Kind::DataSet) stack.pop_back();
        at += e.header;
        continue;
      }
      if (undefined) {
        if (depth(stack) >= kMaxDepth) return too_deep(at);
        const bool sequence = vr_is(e.vr, "SQ") || vr_is(e.vr, "UN") || (e.vr[0] == 0 && !e.is(0x7fe0, 0x0010));
        Syntax inner = level.syntax;
        if (vr_is(e.vr, "UN")) inner = Syntax{false, false};
        stack.push_back({sequence ? Kind::Items : Kind::Fragments, kNoEnd, inner});
        at += e.header;
        continue;
      }
      if (!fits(at, e)) return false;
      if (e.length >= 8 && (vr_is(e.vr, "SQ") || vr_is(e.vr, "UN") || e.vr[0] == 0) &&
          starts_with_item(at, e, level.syntax)) {
        // A sequence of a given length (explicit SQ; an implicit or UN
        // value that starts with an item, which GDCM parses as one): its
        // items' elements are checked too, since GDCM reads them.
        if (depth(stack) >= kMaxDepth) return too_deep(at);
        Syntax inner = level.syntax;
        if (vr_is(e.vr, "UN")) inner = Syntax{false, false};
        stack.push_back({Kind::Items, at + e.header + e.length, inner});
        at += e.header;
        continue;
      }
      at += e.header + e.length;
    }
  }

  bool starts_with_item(uint64_t at, const Element& e, Syntax s) {
    uint8_t b[4];
    if (!m_bytes.read(at + e.header, 4, b)) return false;
    return u16(b, s.big_endian) == 0xfffe && u16(b + 2, s.big_endian) == 0xe000;
  }

  // Sequences (and encapsulated pixel data) open on the stack.
  template <class Stack>
  static size_t depth(const Stack& stack) {
    size_t n = 0;
    for (const auto& l : stack) n += l.kind != decltype(l.kind)::DataSet;
    return n;
  }
  bool too_deep(uint64_t at) {
    return problem("nests sequences more than " + std::to_string(kMaxDepth) + " deep (byte " + pos(at) + ")");
  }

  const std::string& transfer_syntax() const { return m_transfer_syntax; }
  const std::string& what() const { return m_problem; }

 private:
  bool problem(const std::string& p) {
    m_problem = p;
    return false;
  }
  std::string pos(uint64_t at) const { return std::to_string(at) + m_where; }

  Bytes& m_bytes;
  std::string m_where;
  std::string m_problem;
  std::string m_transfer_syntax;
  bool m_have_transfer_syntax = false;
};

// Raw deflate (RFC 1951, PS3.5 A.5) of bytes [at, end) into a string of at
// most `cap` bytes; false when it is not a deflate stream or inflates past cap.
bool inflate_rest(Bytes& bytes, uint64_t at, size_t cap, std::string& out, std::string& why) {
  z_stream z{};
  if (inflateInit2(&z, -MAX_WBITS) != Z_OK) {
    why = "zlib cannot start";
    return false;
  }
  std::vector<uint8_t> in(size_t(1) << 16);
  std::vector<char> chunk(size_t(1) << 16);
  int rc = Z_OK;
  while (rc != Z_STREAM_END && at < bytes.size()) {
    const size_t n = size_t(std::min<uint64_t>(in.size(), bytes.size() - at));
    if (!bytes.read(at, n, in.data())) break;
    at += n;
    z.next_in = in.data();
    z.avail_in = unsigned(n);
    do {
      z.next_out = reinterpret_cast<Bytef*>(chunk.data());
      z.avail_out = unsigned(chunk.size());
      rc = inflate(&z, Z_NO_FLUSH);
      if (rc != Z_OK && rc != Z_STREAM_END && rc != Z_BUF_ERROR) {
        why = "its deflate-encoded data set is corrupt (zlib: " + std::string(z.msg ? z.msg : "error") + ")";
        inflateEnd(&z);
        return false;
      }
      const size_t got = chunk.size() - z.avail_out;
      if (out.size() + got > cap) {
        why = "its deflate-encoded data set inflates past the memory limit (" + format_bytes(cap) + ")";
        inflateEnd(&z);
        return false;
      }
      out.append(chunk.data(), got);
    } while (z.avail_out == 0 && rc != Z_STREAM_END);
  }
  // A truncated stream gives what it holds (GDCM reads as far), walked as such.
  inflateEnd(&z);
  return true;
}

}  // namespace

std::string dicom_framing_problem(const std::string& path) {
  std::shared_ptr<const std::string> memory = memory_file(path);
  int fd = -1;
  std::unique_ptr<Bytes> bytes;
  if (memory) {
    bytes = std::make_unique<Bytes>(memory);
  } else {
    const FileStatus st = file_status(path);
    if (!st.exists || st.directory) return "";  // the caller says what it is
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return "";  // GDCM says it cannot open it
    bytes = std::make_unique<Bytes>(fd, st.size);
  }
  struct Close {
    int fd;
    ~Close() {
      if (fd >= 0) ::close(fd);
    }
  } close_fd{fd};

  Walk walk(*bytes, "");
  uint64_t at = 0;
  uint8_t b[8];
  uint8_t magic[4];
  Syntax syntax;
  if (bytes->read(128, 4, magic) && std::memcmp(magic, "DICM", 4) == 0) {
    at = 132;
    if (!walk.meta(at)) return walk.what();
  } else {
    // No preamble (PS3.10 files have one; older ones start with an element).
    // Too short for one element (GDCM asserts on the stream's end).
    if (!bytes->read(0, 8, b)) return "holds " + std::to_string(bytes->size()) + " bytes, too few for one data element";
    const uint16_t group = u16(b, false);
    if (group == 0x0002) {
      if (!walk.meta(at)) return walk.what();
    } else if (group == 0x0800) {
      syntax = Syntax{is_vr(b + 4), true};
    } else if (group == 0x0008 || u16(b + 2, false) == 0x0010 || is_vr(b + 4) ||
               (u32(b, false) == 0 && u32(b + 4, false) == 4)) {
      syntax = Syntax{is_vr(b + 4), false};
    } else {
      return "";  // not DICOM: GDCM refuses it ("Cannot find DICOM type")
    }
  }
  const std::string& ts = walk.transfer_syntax();
  if (ts == "1.2.840.10008.1.2") syntax = Syntax{false, false};
  if (ts == "1.2.840.10008.1.2.2") syntax = Syntax{true, true};
  if (ts.empty() && at > 0) {
    // No transfer syntax in the meta information: as GDCM guesses it.
    if (bytes->read(at, 8, b)) syntax = Syntax{is_vr(b + 4), false};
  }
  if (ts == "1.2.840.10008.1.2.1.99") {
    auto inflated = std::make_shared<std::string>();
    std::string why;
    if (!inflate_rest(*bytes, at, memory_limit(), *inflated, why)) return why;
    Bytes data_set(inflated);
    Walk inner(data_set, " of the inflated data set");
    if (!inner.data_set(0, Syntax{})) return inner.what();
    return "";
  }
  if (!walk.data_set(at, syntax)) return walk.what();
  return "";
}

}  // namespace optivol
