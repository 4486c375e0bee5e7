// The byte level of share links (private to mrta_share): varints, exact numbers, packed
// bit fields, base64url and CRC-32. Readers throw std::invalid_argument("share link:
// corrupted (...)") on anything out of bounds, so a link can never read past its end.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace mrta::share::bytes {

/// Appends to a byte string.
class Writer {
 public:
  void U8(uint32_t v) { m_out.push_back(static_cast<char>(v & 0xFF)); }
  void U16(uint32_t v) { U8(v), U8(v >> 8); }  ///< little-endian
  void U32(uint32_t v) { U16(v & 0xFFFF), U16(v >> 16); }
  /// LEB128: 7 bits a byte, low first, the high bit set on all but the last.
  void Varint(uint64_t v);
  /// Zigzag, then Varint: 0, -1, 1, -2 ... -> 0, 1, 2, 3 ...
  void SignedVarint(int64_t v);
  /// An exact double: Varint(2k) if v == k / 1000.0 for an integer k >= 0, else
  /// Varint(1) and the 8 bytes of the IEEE-754 value, little-endian.
  void Number(double v);
  /// Varint(length), then the bytes.
  void String(const std::string& s);
  void Bytes(const std::string& s) { m_out += s; }
  const std::string& data() const { return m_out; }

 private:
  std::string m_out;
};

/// Reads what Writer wrote, bounds-checked.
class Reader {
 public:
  Reader(const std::string& data, size_t begin, size_t end) : m_data(data), m_at(begin), m_end(end) {}
  uint32_t U8();
  uint32_t U16();
  uint32_t U32();
  uint64_t Varint();
  int64_t SignedVarint();
  /// A Varint that must be <= `max` (else corrupted, naming `what`).
  uint64_t Bounded(uint64_t max, const char* what);
  /// A Number that must be finite.
  double Number(const char* what);
  /// A String of at most `maxBytes`.
  std::string String(size_t maxBytes, const char* what);
  /// The next `n` bytes (checked against what is left).
  std::string Take(size_t n, const char* what);
  size_t Left() const { return m_end - m_at; }

 private:
  const std::string& m_data;
  size_t m_at, m_end;
};

/// Packs fields of 1 ... 64 bits, most significant bit first; Finish() pads with zeros.
class BitWriter {
 public:
  void Put(uint64_t value, int bits);
  std::string Finish();

 private:
  std::string m_out;
  uint64_t m_acc = 0;
  int m_bits = 0;  // bits waiting in m_acc
};

/// Reads what BitWriter wrote from a byte string.
class BitReader {
 public:
  explicit BitReader(std::string bytes) : m_in(std::move(bytes)) {}
  uint64_t Get(int bits);
  /// Every padding bit after the last field is zero (else the link was altered).
  bool PaddingIsZero() const;

 private:
  std::string m_in;
  size_t m_bit = 0;  // next bit, counted from the first byte's most significant
};

/// RFC 4648 base64url, no padding.
std::string Base64UrlEncode(const std::string& bytes);
/// The inverse ('=' padding allowed). Sets `canonical` to false if the text is not what
/// Base64UrlEncode would write for the bytes returned: a dangling last character (dropped)
/// or non-zero unused bits in the last one (a truncated or altered link; the caller says
/// which). Throws std::invalid_argument naming the first bad character and its position.
std::string Base64UrlDecode(const std::string& text, bool* canonical);

/// CRC-32 of IEEE 802.3 (zlib's crc32, PNG's): reflected 0xEDB88320, init and final ~0.
uint32_t Crc32(const std::string& bytes);

/// Throws std::invalid_argument("share link: corrupted (" + detail + ")").
[[noreturn]] void Corrupted(const std::string& detail);

}  // namespace mrta::share::bytes
