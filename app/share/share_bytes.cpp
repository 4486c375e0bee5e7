#include "share/share_bytes.h"

#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace mrta::share::bytes {

namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";

/// The value of a base64url character, or -1.
int Sextet(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '-') return 62;
  if (c == '_') return 63;
  return -1;
}

std::array<uint32_t, 256> CrcTable() {
  std::array<uint32_t, 256> t{};
  for (uint32_t n = 0; n < 256; ++n) {
    uint32_t c = n;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[n] = c;
  }
  return t;
}

/// Numbers written as thousandths: below 2^50, so k / 1000.0 is computed from an exact k.
constexpr double kMaxMilli = 1125899906842624.0;

}  // namespace

void Corrupted(const std::string& detail) {
  throw std::invalid_argument("share link: corrupted (" + detail + ")");
}

// [SECTION] Writer

void Writer::Varint(uint64_t v) {
  while (v >= 0x80) {
    U8(static_cast<uint32_t>(v & 0x7F) | 0x80);
    v >>= 7;
  }
  U8(static_cast<uint32_t>(v));
}

void Writer::SignedVarint(int64_t v) {
  Varint(v < 0 ? ~(static_cast<uint64_t>(v) << 1) : static_cast<uint64_t>(v) << 1);
}

void Writer::Number(double v) {
  const double milli = std::round(v * 1000.0);
  if (v >= 0 && milli < kMaxMilli && milli / 1000.0 == v) {
    Varint(static_cast<uint64_t>(milli) << 1);
    return;
  }
  Varint(1);
  uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  U32(static_cast<uint32_t>(bits)), U32(static_cast<uint32_t>(bits >> 32));
}

void Writer::String(const std::string& s) {
  Varint(s.size());
  m_out += s;
}

// [SECTION] Reader

uint32_t Reader::U8() {
  if (m_at >= m_end) Corrupted("the record ends early");
  return static_cast<unsigned char>(m_data[m_at++]);
}

uint32_t Reader::U16() {
  const uint32_t lo = U8();
  return lo | U8() << 8;
}

uint32_t Reader::U32() {
  const uint32_t lo = U16();
  return lo | U16() << 16;
}

uint64_t Reader::Varint() {
  uint64_t v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    const uint32_t b = U8();
    if (shift == 63 && b > 1) break;
    v |= static_cast<uint64_t>(b & 0x7F) << shift;
    if (!(b & 0x80)) return v;
  }
  Corrupted("a number is too long");
}

int64_t Reader::SignedVarint() {
  const uint64_t z = Varint();
  return (z & 1) ? static_cast<int64_t>(~(z >> 1)) : static_cast<int64_t>(z >> 1);
}

uint64_t Reader::Bounded(uint64_t max, const char* what) {
  const uint64_t v = Varint();
  if (v > max) Corrupted(std::string(what) + " " + std::to_string(v) + " is out of range");
  return v;
}

double Reader::Number(const char* what) {
  const uint64_t tag = Varint();
  double v = 0;
  if (!(tag & 1)) {
    v = static_cast<double>(tag >> 1) / 1000.0;
  } else if (tag == 1) {
    const uint64_t lo = U32();
    const uint64_t bits = lo | static_cast<uint64_t>(U32()) << 32;
    std::memcpy(&v, &bits, sizeof v);
  } else {
    Corrupted(std::string(what) + ": unknown number form");
  }
  if (!std::isfinite(v)) Corrupted(std::string(what) + " is not finite");
  return v;
}

std::string Reader::String(size_t maxBytes, const char* what) {
  return Take(Bounded(maxBytes, what), what);
}

std::string Reader::Take(size_t n, const char* what) {
  if (n > Left()) Corrupted(std::string(what) + " goes past the end of the record");
  std::string out = m_data.substr(m_at, n);
  m_at += n;
  return out;
}

// [SECTION] Bits

void BitWriter::Put(uint64_t value, int bits) {
  for (int i = bits - 1; i >= 0; --i) {
    m_acc = (m_acc << 1) | ((value >> i) & 1);
    if (++m_bits == 8) {
      m_out.push_back(static_cast<char>(m_acc));
      m_acc = 0, m_bits = 0;
    }
  }
}

std::string BitWriter::Finish() {
  if (m_bits > 0) Put(0, 8 - m_bits);
  return m_out;
}

uint64_t BitReader::Get(int bits) {
  uint64_t v = 0;
  for (int i = 0; i < bits; ++i, ++m_bit) {
    const unsigned char byte = static_cast<unsigned char>(m_in[m_bit / 8]);
    v = (v << 1) | ((byte >> (7 - m_bit % 8)) & 1);
  }
  return v;
}

bool BitReader::PaddingIsZero() const {
  if (m_bit % 8 == 0) return true;
  const unsigned char last = static_cast<unsigned char>(m_in[m_bit / 8]);
  return (last & ((1u << (8 - m_bit % 8)) - 1)) == 0;
}

// [SECTION] Base64url and CRC-32

std::string Base64UrlEncode(const std::string& in) {
  std::string out;
  out.reserve((in.size() * 4 + 2) / 3);
  for (size_t i = 0; i < in.size(); i += 3) {
    const size_t n = std::min<size_t>(3, in.size() - i);
    uint32_t v = 0;
    for (size_t k = 0; k < 3; ++k) v = v << 8 | (k < n ? static_cast<unsigned char>(in[i + k]) : 0u);
    for (size_t k = 0; k < n + 1; ++k) out.push_back(kAlphabet[(v >> (18 - 6 * k)) & 63]);
  }
  return out;
}

std::string Base64UrlDecode(const std::string& text, bool* canonical) {
  size_t end = text.size();
  while (end > 0 && text[end - 1] == '=') --end;
  *canonical = end % 4 != 1;  // a lone character holds no whole byte
  std::string out;
  out.reserve(end * 3 / 4);
  uint32_t acc = 0;
  int bits = 0;
  for (size_t i = 0; i < end; ++i) {
    const int v = Sextet(text[i]);
    if (v < 0) {
      const unsigned char c = static_cast<unsigned char>(text[i]);
      const std::string shown = c >= 0x20 && c < 0x7F ? "'" + std::string(1, text[i]) + "'" : "byte " + std::to_string(c);
      Corrupted(shown + " at position " + std::to_string(i) + " is not a base64url character");
    }
    if (i + 1 == end && end % 4 == 1) break;
    acc = (acc << 6) | static_cast<uint32_t>(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((acc >> bits) & 0xFF));
    }
  }
  if ((acc & ((1u << bits) - 1)) != 0) *canonical = false;
  return out;
}

uint32_t Crc32(const std::string& bytes) {
  static const std::array<uint32_t, 256> table = CrcTable();
  uint32_t c = 0xFFFFFFFFu;
  for (unsigned char b : bytes) c = table[(c ^ b) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

}  // namespace mrta::share::bytes
