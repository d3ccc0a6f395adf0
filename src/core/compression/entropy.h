// Internal: an adaptive binary range coder (the LZMA "rc" scheme: 11-bit probabilities, carry propagation
// through a cached byte) and an adaptive integer model on top of it (zero flag, sign, Elias-gamma length in
// unary, mantissa bits), each bit with its own adaptive probability.
#pragma once

#include <array>
#include <bit>
#include <cstdint>
#include <string>
#include <vector>

namespace meshreel::entropy {

class RangeEncoder {
 public:
  void encode(uint16_t& p, int bit) {
    const uint32_t bound = (range_ >> 11) * p;
    if (!bit) {
      range_ = bound;
      p = uint16_t(p + ((2048 - p) >> 5));
    } else {
      low_ += bound;
      range_ -= bound;
      p = uint16_t(p - (p >> 5));
    }
    while (range_ < (1u << 24)) {
      range_ <<= 8;
      shift_low();
    }
  }
  std::string finish() {
    for (int i = 0; i < 5; ++i) shift_low();
    return std::move(out_);
  }

 private:
  void shift_low() {
    if (uint32_t(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      const uint8_t carry = uint8_t(low_ >> 32);
      uint8_t temp = cache_;
      do {
        out_.push_back(char(uint8_t(temp + carry)));
        temp = 0xFF;
      } while (--cache_size_ != 0);
      cache_ = uint8_t(low_ >> 24);
    }
    ++cache_size_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }
  uint64_t low_ = 0;
  uint32_t range_ = 0xFFFFFFFFu;
  uint8_t cache_ = 0;
  uint64_t cache_size_ = 1;
  std::string out_;
};

class RangeDecoder {
 public:
  RangeDecoder(const char* data, size_t size)
      : p_(reinterpret_cast<const uint8_t*>(data)), end_(p_ + size) {
    for (int i = 0; i < 5; ++i) code_ = (code_ << 8) | next();
  }
  int decode(uint16_t& p) {
    const uint32_t bound = (range_ >> 11) * p;
    int bit;
    if (code_ < bound) {
      range_ = bound;
      p = uint16_t(p + ((2048 - p) >> 5));
      bit = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      p = uint16_t(p - (p >> 5));
      bit = 1;
    }
    while (range_ < (1u << 24)) {
      range_ <<= 8;
      code_ = (code_ << 8) | next();
    }
    return bit;
  }
  // Bytes asked for past the end: a valid stream needs none.
  size_t overrun() const { return overrun_; }

 private:
  uint8_t next() {
    if (p_ < end_) return *p_++;
    ++overrun_;
    return 0;
  }
  const uint8_t* p_;
  const uint8_t* end_;
  uint32_t range_ = 0xFFFFFFFFu;
  uint32_t code_ = 0;
  size_t overrun_ = 0;
};

constexpr int kContexts = 5;
constexpr int kMaxBits = 30;  // |value| < 2^30

struct IntModel {
  IntModel() {
    for (auto* a : {zero.data(), sign.data()}) std::fill(a, a + kContexts, uint16_t(1024));
    for (auto& u : unary) u.fill(1024);
    for (auto& m : mant) m.fill(1024);
  }
  std::array<uint16_t, kContexts> zero, sign;
  std::array<std::array<uint16_t, kMaxBits + 1>, kContexts> unary;
  std::array<std::array<uint16_t, kMaxBits + 1>, kMaxBits + 1> mant;
};

inline void encode_int(RangeEncoder& enc, IntModel& m, int ctx, int32_t r) {
  enc.encode(m.zero[size_t(ctx)], r != 0);
  if (r == 0) return;
  enc.encode(m.sign[size_t(ctx)], r < 0);
  const uint32_t a = uint32_t(r < 0 ? -int64_t(r) : int64_t(r));
  const int e = std::bit_width(a);  // 1..kMaxBits
  for (int i = 1; i < e; ++i) enc.encode(m.unary[size_t(ctx)][size_t(i - 1)], 1);
  if (e < kMaxBits) enc.encode(m.unary[size_t(ctx)][size_t(e - 1)], 0);
  for (int b = e - 2; b >= 0; --b) enc.encode(m.mant[size_t(e)][size_t(b)], int((a >> b) & 1u));
}

// False on a length beyond kMaxBits (corrupt stream).
inline bool decode_int(RangeDecoder& dec, IntModel& m, int ctx, int32_t& r) {
  if (!dec.decode(m.zero[size_t(ctx)])) {
    r = 0;
    return true;
  }
  const bool neg = dec.decode(m.sign[size_t(ctx)]);
  int e = 1;
  while (e < kMaxBits && dec.decode(m.unary[size_t(ctx)][size_t(e - 1)])) ++e;
  uint32_t a = 1;
  for (int b = e - 2; b >= 0; --b) a = (a << 1) | uint32_t(dec.decode(m.mant[size_t(e)][size_t(b)]));
  r = neg ? -int32_t(a) : int32_t(a);
  return true;
}

// Context from the mean magnitude of neighbouring residuals.
inline int activity_context(int64_t abs_sum, int count) {
  if (count == 0 || abs_sum == 0) return 0;
  const int64_t c = count;
  if (abs_sum <= c) return 1;
  if (abs_sum <= 3 * c) return 2;
  if (abs_sum <= 8 * c) return 3;
  return 4;
}

}  // namespace meshreel::entropy
