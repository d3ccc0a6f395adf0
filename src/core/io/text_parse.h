// Small helpers shared by the text readers (OBJ, MTL, ascii PLY): whitespace tokenising without copies and
// strict number parsing that rejects NaN, infinity and trailing junk.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace meshreel::text {

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// Returns the next whitespace-separated token of `line` (advancing it), or an empty view at the end.
inline std::string_view next_token(std::string_view& line) {
  size_t i = 0;
  while (i < line.size() && is_space(line[i])) ++i;
  size_t j = i;
  while (j < line.size() && !is_space(line[j])) ++j;
  std::string_view tok = line.substr(i, j - i);
  line.remove_prefix(j);
  return tok;
}

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

enum class NumberError { None, NotANumber, NotFinite, OutOfRange };

inline NumberError parse_double(std::string_view tok, double& out) {
  if (tok.empty()) return NumberError::NotANumber;
  const char* first = tok.data();
  if (*first == '+') ++first;  // from_chars does not take a leading '+', which some writers emit
  auto [ptr, ec] = std::from_chars(first, tok.data() + tok.size(), out);
  if (ec == std::errc::result_out_of_range) return NumberError::OutOfRange;
  if (ec != std::errc() || ptr != tok.data() + tok.size()) return NumberError::NotANumber;
  if (!std::isfinite(out)) return NumberError::NotFinite;
  return NumberError::None;
}

inline NumberError parse_int64(std::string_view tok, int64_t& out) {
  if (tok.empty()) return NumberError::NotANumber;
  const char* first = tok.data();
  if (*first == '+') ++first;
  auto [ptr, ec] = std::from_chars(first, tok.data() + tok.size(), out);
  if (ec == std::errc::result_out_of_range) return NumberError::OutOfRange;
  if (ec != std::errc() || ptr != tok.data() + tok.size()) return NumberError::NotANumber;
  return NumberError::None;
}

inline const char* describe(NumberError e) {
  switch (e) {
    case NumberError::None: return "ok";
    case NumberError::NotANumber: return "is not a number";
    case NumberError::NotFinite: return "is not finite (NaN or infinity)";
    case NumberError::OutOfRange: return "is out of range";
  }
  return "is invalid";
}

}  // namespace meshreel::text
