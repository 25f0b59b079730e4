// NumPy arrays in files: .npy (format 1.0) and .npz (a zip archive of .npy members), written and
// read without a zip library. Members are written stored (uncompressed, as numpy.savez does) with
// their CRC-32; reading accepts stored members only (numpy.savez_compressed deflates: an error
// says so), with or without zip64 extra fields (numpy writes them), and checks every CRC.
//
// Arrays are C-order, little-endian. Supported dtypes: '<f8', '<f4', '<i8', '<i4', '<u8',
// '<u4', '|u1' and '<U<n>' (fixed-width unicode strings, UTF-32 in the file, ASCII here).
// Errors are evtraj::Error naming the source (file name), the member, the byte offset and what
// was expected. Thread-safe (pure functions).
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace evtraj {

// One array: its dtype as NumPy spells it, its shape and its raw little-endian bytes.
struct NpyArray {
  std::string dtype;
  std::vector<int64_t> shape;
  std::string data;

  // Elements (the product of shape; 1 for a 0-d array).
  int64_t size() const;
  // Bytes per element of `dtype` (throws on an unsupported dtype).
  size_t item_bytes() const;

  static NpyArray Float64(std::vector<int64_t> shape, const std::vector<double>& values);
  static NpyArray Int64(std::vector<int64_t> shape, const std::vector<int64_t>& values);
  static NpyArray Int32(std::vector<int64_t> shape, const std::vector<int32_t>& values);
  static NpyArray Uint8(std::vector<int64_t> shape, const std::vector<uint8_t>& values);
  // A 0-d '<U<n>' array holding `text` (ASCII).
  static NpyArray String(const std::string& text);

  // The elements converted: floating dtypes to double; integer dtypes to int64 (an unsigned
  // value above INT64_MAX is an error); a '<U' array's first element as text. Throws
  // evtraj::Error naming `what` when the dtype is of the wrong kind.
  std::vector<double> ToDoubles(const std::string& what) const;
  std::vector<int64_t> ToInt64s(const std::string& what) const;
  std::string ToText(const std::string& what) const;
};

// An .npz's members, by name without the ".npy" suffix, in archive order.
using NpzMembers = std::vector<std::pair<std::string, NpyArray>>;

// CRC-32 (IEEE 802.3, reflected, as zip and zlib compute it) of `bytes`, continuing from `crc`.
uint32_t Crc32(std::string_view bytes, uint32_t crc = 0);

// The .npy file of `array` (header padded to a multiple of 64 bytes, as NumPy writes it).
std::string EncodeNpy(const NpyArray& array);
// Parses an .npy file; `source` names it in errors.
NpyArray DecodeNpy(std::string_view bytes, const std::string& source);

// The .npz archive of `members` (each stored as "<name>.npy"); names must be distinct and
// non-empty. Deterministic: fixed timestamps, so the same arrays give the same bytes.
std::string EncodeNpz(const NpzMembers& members);
// Parses an .npz archive (its central directory, then each member's local header and data);
// `source` names it in errors.
NpzMembers DecodeNpz(std::string_view bytes, const std::string& source);

// EncodeNpz written atomically to `path`; DecodeNpz of the file at `path`.
void WriteNpz(const std::filesystem::path& path, const NpzMembers& members);
NpzMembers ReadNpz(const std::filesystem::path& path);

// The member `name` of `members`; throws evtraj::Error naming `source` and the members present.
const NpyArray& NpzMember(const NpzMembers& members, const std::string& name,
                          const std::string& source);

}  // namespace evtraj
