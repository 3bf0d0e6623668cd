// The framing of a DICOM file checked before GDCM reads it: every data
// element's header complete and every length it claims within the bytes the
// file holds (DICOM PS3.5 §7.1 data elements, §7.5 nested data sets, A.4
// encapsulated pixel data).
//
// Why optivol walks the elements itself, given GDCM: GDCM (3.0, as Debian
// builds it, with assertions on) allocates whatever length an element claims
// before it reads the value (2 to 4 GB from a 1 KiB file) and aborts the
// process on a truncated or lying file meta information; the fuzz campaign
// found both within seconds (docs/reliability.md). The walk reads only
// element headers (tag, VR, length) and skips values, so it costs a few
// hundred small reads for a slice; it does not interpret a value except the
// transfer syntax UID. It is no second DICOM reader: what it passes, GDCM
// still parses and may still refuse.
#pragma once

#include <string>

namespace optivol {

// "" when the framing of `path` is sound (or the file is not DICOM at all,
// which GDCM then says), else what is wrong, naming the element and its
// offset: "(0028,0010) at byte 312 claims 4294967040 bytes; 1200 are left".
// Reads the disk or the virtual file layer (util/mapped_file.h); a
// deflate-encoded data set is inflated (zlib) up to the memory limit.
std::string dicom_framing_problem(const std::string& path);

}  // namespace optivol
