#include "evtraj/core/util/npz.h"

#include <array>
#include <cstring>
#include <limits>
#include <set>

#include "evtraj/core/util/atomic_file.h"
#include "evtraj/core/util/error.h"

namespace evtraj {

namespace {

constexpr uint32_t kLocalSignature = 0x04034b50;
constexpr uint32_t kCentralSignature = 0x02014b50;
constexpr uint32_t kEndSignature = 0x06054b50;
constexpr uint32_t kZip64EndSignature = 0x06064b50;
constexpr uint32_t kZip64LocatorSignature = 0x07064b50;
// 1980-01-01 00:00, the earliest DOS date: fixed so that equal arrays give equal files.
constexpr uint16_t kDosDate = (1 << 5) | 1;

void Put16(std::string& out, uint16_t v) {
  out += static_cast<char>(v & 0xFF);
  out += static_cast<char>(v >> 8);
}
void Put32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFF);
}

// Bounds-checked little-endian reads from an archive, errors naming the source and offset.
class Reader {
 public:
  Reader(std::string_view bytes, const std::string& source) : bytes_(bytes), source_(source) {}

  uint64_t Le(uint64_t offset, int width, const char* field) const {
    Need(offset, static_cast<uint64_t>(width), field);
    uint64_t v = 0;
    for (int i = width - 1; i >= 0; --i)
      v = (v << 8) | static_cast<unsigned char>(bytes_[offset + static_cast<uint64_t>(i)]);
    return v;
  }
  std::string_view Bytes(uint64_t offset, uint64_t count, const char* field) const {
    Need(offset, count, field);
    return bytes_.substr(offset, count);
  }
  void Need(uint64_t offset, uint64_t count, const char* field) const {
    EVTRAJ_CHECK(offset <= bytes_.size() && count <= bytes_.size() - offset, source_,
                 ": truncated zip archive: ", field, " at byte offset ", offset, " needs ", count,
                 " bytes, the file has ", bytes_.size());
  }
  size_t size() const { return bytes_.size(); }
  const std::string& source() const { return source_; }

 private:
  std::string_view bytes_;
  const std::string& source_;
};

// The value of `key` in an .npy header dictionary (text up to the next top-level ", '" or "}").
std::string DictValue(const std::string& dict, const std::string& key, const std::string& source) {
  const std::string quoted = "'" + key + "'";
  size_t at = dict.find(quoted);
  EVTRAJ_CHECK(at != std::string::npos, source, ": npy header has no ", quoted, " (header: ", dict,
               ")");
  at = dict.find(':', at + quoted.size());
  EVTRAJ_CHECK(at != std::string::npos, source, ": npy header: no ':' after ", quoted);
  ++at;
  while (at < dict.size() && dict[at] == ' ') ++at;
  int depth = 0;
  size_t end = at;
  for (; end < dict.size(); ++end) {
    const char c = dict[end];
    if (c == '(' || c == '[') ++depth;
    if (c == ')' || c == ']') --depth;
    if (depth == 0 && (c == ',' || c == '}')) break;
  }
  // a tuple's closing parenthesis is part of the value
  return dict.substr(at, end - at);
}

int64_t ParseDim(const std::string& text, const std::string& source) {
  EVTRAJ_CHECK(!text.empty() && text.size() <= 18 &&
                   text.find_first_not_of("0123456789") == std::string::npos,
               source, ": npy shape: '", text, "' is not a non-negative integer");
  return std::stoll(text);
}

std::vector<int64_t> ParseShape(const std::string& value, const std::string& source) {
  EVTRAJ_CHECK(value.size() >= 2 && value.front() == '(' && value.back() == ')', source,
               ": npy shape '", value, "': expected a tuple such as (3, 4)");
  std::vector<int64_t> shape;
  std::string item;
  for (char c : value.substr(1, value.size() - 2)) {
    if (c == ' ') continue;
    if (c == ',') {
      shape.push_back(ParseDim(item, source));
      item.clear();
    } else {
      item += c;
    }
  }
  if (!item.empty()) shape.push_back(ParseDim(item, source));
  return shape;
}

template <typename T>
NpyArray Make(const char* dtype, std::vector<int64_t> shape, const std::vector<T>& values) {
  NpyArray a;
  a.dtype = dtype;
  a.shape = std::move(shape);
  EVTRAJ_CHECK(a.size() == static_cast<int64_t>(values.size()), "NpyArray: shape holds ", a.size(),
               " elements, ", values.size(), " given");
  a.data.resize(values.size() * sizeof(T));
  // the host is little-endian (x86-64, aarch64), as the '<' dtypes are
  if (!values.empty()) std::memcpy(a.data.data(), values.data(), a.data.size());
  return a;
}

template <typename T>
T Load(const std::string& data, size_t i) {
  T v;
  std::memcpy(&v, data.data() + i * sizeof(T), sizeof(T));
  return v;
}

}  // namespace

int64_t NpyArray::size() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

size_t NpyArray::item_bytes() const {
  if (dtype == "<f8" || dtype == "<i8" || dtype == "<u8") return 8;
  if (dtype == "<f4" || dtype == "<i4" || dtype == "<u4") return 4;
  if (dtype == "|u1" || dtype == "<u1") return 1;
  if (dtype.size() > 2 && dtype.compare(0, 2, "<U") == 0 &&
      dtype.find_first_not_of("0123456789", 2) == std::string::npos && dtype.size() <= 8)
    return 4 * std::stoul(dtype.substr(2));
  Fail("unsupported npy dtype '", dtype,
       "': expected one of <f8, <f4, <i8, <i4, <u8, <u4, |u1, <U<n> (little-endian, not "
       "structured)");
}

NpyArray NpyArray::Float64(std::vector<int64_t> shape, const std::vector<double>& values) {
  return Make("<f8", std::move(shape), values);
}
NpyArray NpyArray::Int64(std::vector<int64_t> shape, const std::vector<int64_t>& values) {
  return Make("<i8", std::move(shape), values);
}
NpyArray NpyArray::Int32(std::vector<int64_t> shape, const std::vector<int32_t>& values) {
  return Make("<i4", std::move(shape), values);
}
NpyArray NpyArray::Uint8(std::vector<int64_t> shape, const std::vector<uint8_t>& values) {
  return Make("|u1", std::move(shape), values);
}
NpyArray NpyArray::String(const std::string& text) {
  NpyArray a;
  a.dtype = "<U" + std::to_string(std::max<size_t>(1, text.size()));
  for (unsigned char c : text) {
    EVTRAJ_CHECK(c < 0x80, "NpyArray::String: non-ASCII text '", text, "'");
    a.data += static_cast<char>(c);
    a.data.append(3, '\0');
  }
  if (text.empty()) a.data.assign(4, '\0');
  return a;
}

std::vector<double> NpyArray::ToDoubles(const std::string& what) const {
  const size_t n = static_cast<size_t>(size());
  std::vector<double> out(n);
  if (dtype == "<f8") {
    for (size_t i = 0; i < n; ++i) out[i] = Load<double>(data, i);
  } else if (dtype == "<f4") {
    for (size_t i = 0; i < n; ++i) out[i] = Load<float>(data, i);
  } else {
    Fail(what, ": dtype '", dtype, "', expected a floating-point array (<f8 or <f4)");
  }
  return out;
}

std::vector<int64_t> NpyArray::ToInt64s(const std::string& what) const {
  const size_t n = static_cast<size_t>(size());
  std::vector<int64_t> out(n);
  for (size_t i = 0; i < n; ++i) {
    if (dtype == "<i8") {
      out[i] = Load<int64_t>(data, i);
    } else if (dtype == "<i4") {
      out[i] = Load<int32_t>(data, i);
    } else if (dtype == "<u4") {
      out[i] = Load<uint32_t>(data, i);
    } else if (dtype == "|u1" || dtype == "<u1") {
      out[i] = Load<uint8_t>(data, i);
    } else if (dtype == "<u8") {
      const uint64_t v = Load<uint64_t>(data, i);
      EVTRAJ_CHECK(v <= static_cast<uint64_t>(std::numeric_limits<int64_t>::max()), what,
                   ": element ", i, " = ", v, " exceeds the int64 range");
      out[i] = static_cast<int64_t>(v);
    } else {
      Fail(what, ": dtype '", dtype, "', expected an integer array (<i8, <i4, <u8, <u4, |u1)");
    }
  }
  return out;
}

std::string NpyArray::ToText(const std::string& what) const {
  EVTRAJ_CHECK(dtype.compare(0, 2, "<U") == 0, what, ": dtype '", dtype,
               "', expected a string (numpy '<U' array, e.g. numpy.array('px'))");
  EVTRAJ_CHECK(size() >= 1, what, ": an empty string array");
  std::string text;
  const size_t chars = item_bytes() / 4;
  for (size_t k = 0; k < chars; ++k) {
    const uint32_t c = Load<uint32_t>(data, k);
    if (c == 0) break;
    EVTRAJ_CHECK(c < 0x80, what, ": non-ASCII character U+", c);
    text += static_cast<char>(c);
  }
  return text;
}

uint32_t Crc32(std::string_view bytes, uint32_t crc) {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (unsigned char b : bytes) crc = table[(crc ^ b) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

namespace {

// The .npy header of `array` (magic, version, length, dictionary padded to 64 bytes).
std::string NpyHeader(const NpyArray& array) {
  EVTRAJ_CHECK(array.data.size() == static_cast<size_t>(array.size()) * array.item_bytes(),
               "EncodeNpy: ", array.data.size(), " data bytes for shape of ", array.size(),
               " elements of ", array.item_bytes(), " bytes");
  std::string shape = "(";
  for (size_t i = 0; i < array.shape.size(); ++i) {
    shape += std::to_string(array.shape[i]);
    if (i + 1 < array.shape.size() || array.shape.size() == 1) shape += ",";
    if (i + 1 < array.shape.size()) shape += " ";
  }
  shape += ")";
  std::string dict =
      "{'descr': '" + array.dtype + "', 'fortran_order': False, 'shape': " + shape + ", }";
  // magic (6) + version (2) + header length (2) + dict + '\n', padded to a multiple of 64
  const size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  EVTRAJ_CHECK(dict.size() <= 0xFFFF, "EncodeNpy: header too long");
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  Put16(out, static_cast<uint16_t>(dict.size()));
  return out + dict;
}

}  // namespace

std::string EncodeNpy(const NpyArray& array) { return NpyHeader(array) + array.data; }

NpyArray DecodeNpy(std::string_view bytes, const std::string& source) {
  EVTRAJ_CHECK(bytes.size() >= 10 && bytes.substr(0, 6) == "\x93NUMPY", source,
               ": not an .npy array (expected the magic \\x93NUMPY at byte offset 0)");
  const int major = static_cast<unsigned char>(bytes[6]);
  EVTRAJ_CHECK(major >= 1 && major <= 3, source, ": npy format version ", major,
               " at byte offset 6, expected 1, 2 or 3");
  size_t header_len = 0, start = 0;
  const std::string name = source;
  Reader r(bytes, name);
  if (major == 1) {
    header_len = r.Le(8, 2, "npy header length");
    start = 10;
  } else {
    header_len = r.Le(8, 4, "npy header length");
    start = 12;
  }
  const std::string dict(r.Bytes(start, header_len, "npy header"));
  NpyArray a;
  std::string descr = DictValue(dict, "descr", source);
  EVTRAJ_CHECK(descr.size() >= 2 && descr.front() == '\'' && descr.back() == '\'', source,
               ": npy dtype ", descr, " is not a plain dtype (structured arrays are not read)");
  a.dtype = descr.substr(1, descr.size() - 2);
  const std::string fortran = DictValue(dict, "fortran_order", source);
  EVTRAJ_CHECK(fortran == "False", source, ": fortran_order ", fortran,
               ", expected False (write C-order arrays, numpy.ascontiguousarray)");
  a.shape = ParseShape(DictValue(dict, "shape", source), source);
  size_t item = 0;
  try {
    item = a.item_bytes();
  } catch (const Error& e) {
    Fail(source, ": ", e.what());
  }
  const uint64_t need = static_cast<uint64_t>(a.size()) * item;
  const uint64_t data_at = start + header_len;
  EVTRAJ_CHECK(bytes.size() - data_at == need, source, ": npy data of ", bytes.size() - data_at,
               " bytes from byte offset ", data_at, ", expected ", need, " for shape ",
               DictValue(dict, "shape", source), " of ", a.dtype);
  a.data.assign(bytes.substr(data_at));
  return a;
}

std::string EncodeNpz(const NpzMembers& members) {
  std::string out, central;
  std::set<std::string> names;
  for (const auto& [name, array] : members) {
    EVTRAJ_CHECK(!name.empty() && names.insert(name).second, "EncodeNpz: member name '", name,
                 "' empty or repeated");
    const std::string file = name + ".npy";
    // the member's bytes are header + array.data, appended in place (no copy of the data)
    const std::string header = NpyHeader(array);
    const uint64_t size = header.size() + array.data.size();
    EVTRAJ_CHECK(size < 0xFFFFFFFFull && out.size() + size < 0xFFFFFFFFull, "EncodeNpz: member '",
                 name, "' of ", size, " bytes: archives over 4 GiB are not written (no zip64)");
    const uint32_t crc = Crc32(array.data, Crc32(header));
    const uint32_t offset = static_cast<uint32_t>(out.size());
    auto common = [&](std::string& h) {
      Put16(h, 20);  // version needed: 2.0
      Put16(h, 0);   // flags
      Put16(h, 0);   // method: stored
      Put16(h, 0);   // time
      Put16(h, kDosDate);
      Put32(h, crc);
      Put32(h, static_cast<uint32_t>(size));
      Put32(h, static_cast<uint32_t>(size));
      Put16(h, static_cast<uint16_t>(file.size()));
      Put16(h, 0);  // extra length
    };
    Put32(out, kLocalSignature);
    common(out);
    out += file;
    out += header;
    out += array.data;
    Put32(central, kCentralSignature);
    Put16(central, 20);  // version made by: 2.0, MS-DOS attributes
    common(central);
    Put16(central, 0);  // comment length
    Put16(central, 0);  // disk number
    Put16(central, 0);  // internal attributes
    Put32(central, 0);  // external attributes
    Put32(central, offset);
    central += file;
  }
  EVTRAJ_CHECK(members.size() < 0xFFFF, "EncodeNpz: too many members");
  const uint32_t central_at = static_cast<uint32_t>(out.size());
  out += central;
  Put32(out, kEndSignature);
  Put16(out, 0);
  Put16(out, 0);
  Put16(out, static_cast<uint16_t>(members.size()));
  Put16(out, static_cast<uint16_t>(members.size()));
  Put32(out, static_cast<uint32_t>(central.size()));
  Put32(out, central_at);
  Put16(out, 0);
  return out;
}

NpzMembers DecodeNpz(std::string_view bytes, const std::string& source) {
  Reader r(bytes, source);
  EVTRAJ_CHECK(bytes.size() >= 22, source, ": ", bytes.size(),
               " bytes: not a zip archive (.npz), too short for its end record");
  // the end of central directory record: the last signature within the final 22 + 65535 bytes
  uint64_t end = bytes.size() - 22;
  const uint64_t floor = bytes.size() > 22 + 0xFFFF ? bytes.size() - 22 - 0xFFFF : 0;
  while (r.Le(end, 4, "end record signature") != kEndSignature) {
    EVTRAJ_CHECK(end > floor, source,
                 ": not a zip archive (.npz): no end-of-central-directory record "
                 "(signature PK\\5\\6) in the last 64 KiB");
    --end;
  }
  uint64_t entries = r.Le(end + 10, 2, "entry count");
  uint64_t central_size = r.Le(end + 12, 4, "central directory size");
  uint64_t central_at = r.Le(end + 16, 4, "central directory offset");
  if (entries == 0xFFFF || central_size == 0xFFFFFFFF || central_at == 0xFFFFFFFF) {
    // zip64: the locator just before the end record points at the zip64 end record
    EVTRAJ_CHECK(end >= 20 && r.Le(end - 20, 4, "zip64 locator") == kZip64LocatorSignature, source,
                 ": zip64 sizes in the end record at byte offset ", end,
                 " but no zip64 locator before it");
    const uint64_t z = r.Le(end - 20 + 8, 8, "zip64 end record offset");
    EVTRAJ_CHECK(r.Le(z, 4, "zip64 end record") == kZip64EndSignature, source,
                 ": no zip64 end record at byte offset ", z);
    entries = r.Le(z + 32, 8, "zip64 entry count");
    central_size = r.Le(z + 40, 8, "zip64 central directory size");
    central_at = r.Le(z + 48, 8, "zip64 central directory offset");
  }
  r.Need(central_at, central_size, "central directory");
  NpzMembers members;
  std::set<std::string> names;
  uint64_t at = central_at;
  for (uint64_t i = 0; i < entries; ++i) {
    EVTRAJ_CHECK(r.Le(at, 4, "central directory entry") == kCentralSignature, source,
                 ": central directory entry ", i, " at byte offset ", at,
                 ": bad signature, expected PK\\1\\2");
    const uint64_t flags = r.Le(at + 8, 2, "flags");
    const uint64_t method = r.Le(at + 10, 2, "compression method");
    const uint32_t crc = static_cast<uint32_t>(r.Le(at + 16, 4, "crc-32"));
    uint64_t csize = r.Le(at + 20, 4, "compressed size");
    uint64_t usize = r.Le(at + 24, 4, "uncompressed size");
    const uint64_t name_len = r.Le(at + 28, 2, "name length");
    const uint64_t extra_len = r.Le(at + 30, 2, "extra length");
    const uint64_t comment_len = r.Le(at + 32, 2, "comment length");
    uint64_t local = r.Le(at + 42, 4, "local header offset");
    const std::string file(r.Bytes(at + 46, name_len, "member name"));
    // zip64 extra field (id 1): the 64-bit values of the fields saturated above, in order
    uint64_t x = at + 46 + name_len;
    const uint64_t x_end = x + extra_len;
    while (x + 4 <= x_end) {
      const uint64_t id = r.Le(x, 2, "extra field id");
      const uint64_t len = r.Le(x + 2, 2, "extra field length");
      if (id == 1) {
        uint64_t p = x + 4;
        if (usize == 0xFFFFFFFF) usize = r.Le(p, 8, "zip64 size"), p += 8;
        if (csize == 0xFFFFFFFF) csize = r.Le(p, 8, "zip64 compressed size"), p += 8;
        if (local == 0xFFFFFFFF) local = r.Le(p, 8, "zip64 local header offset");
      }
      x += 4 + len;
    }
    EVTRAJ_CHECK((flags & 1) == 0, source, ": member '", file, "' is encrypted");
    EVTRAJ_CHECK(method == 0, source, ": member '", file, "' is compressed (method ", method,
                 "); only stored members are read: write it with numpy.savez, not "
                 "numpy.savez_compressed");
    EVTRAJ_CHECK(csize == usize, source, ": member '", file, "': stored sizes differ (", csize,
                 " vs ", usize, ")");
    EVTRAJ_CHECK(r.Le(local, 4, "local header") == kLocalSignature, source, ": member '", file,
                 "': no local header (PK\\3\\4) at byte offset ", local);
    const uint64_t data_at =
        local + 30 + r.Le(local + 26, 2, "local name length") + r.Le(local + 28, 2, "local extra");
    const std::string_view data = r.Bytes(data_at, csize, "member data");
    EVTRAJ_CHECK(Crc32(data) == crc, source, ": member '", file, "' at byte offset ", data_at,
                 ": CRC-32 mismatch (the archive is corrupt)");
    EVTRAJ_CHECK(file.size() > 4 && file.compare(file.size() - 4, 4, ".npy") == 0, source,
                 ": member '", file, "' is not an .npy array");
    const std::string name = file.substr(0, file.size() - 4);
    EVTRAJ_CHECK(names.insert(name).second, source, ": member '", file, "' appears twice");
    members.emplace_back(name, DecodeNpy(data, source + ":" + file));
    at += 46 + name_len + extra_len + comment_len;
  }
  return members;
}

void WriteNpz(const std::filesystem::path& path, const NpzMembers& members) {
  WriteFileAtomic(path, EncodeNpz(members));
}

NpzMembers ReadNpz(const std::filesystem::path& path) {
  return DecodeNpz(ReadFile(path), path.string());
}

const NpyArray& NpzMember(const NpzMembers& members, const std::string& name,
                          const std::string& source) {
  std::string present;
  for (const auto& [n, a] : members) {
    if (n == name) return a;
    present += (present.empty() ? "" : ", ") + n;
  }
  Fail(source, ": no member '", name, "' (members: ", present.empty() ? "none" : present, ")");
}

}  // namespace evtraj
