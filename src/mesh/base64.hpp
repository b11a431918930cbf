// Base64 as VTK writes it: one or more padded chunks back to back (a
// compressed array's header and its blocks are encoded separately). The
// chunks are split into segments that decode independently (on several
// threads); the decoding itself is OpenSSL's (EVP_DecodeBlock).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace tetvr::mesh {

struct Base64Segment {
  size_t textBegin = 0, textEnd = 0;  // characters [begin, end) of the text
  size_t out = 0;                     // where its bytes go in the decoded buffer
  size_t bytes = 0;                   // how many it decodes to
};

struct Base64Plan {
  std::vector<Base64Segment> segments;
  size_t bytes = 0;       // decoded size
  size_t badAt = SIZE_MAX;  // a misplaced '=' or a stray last character: its offset in the text
};

// `text` has no whitespace. Segments hold at most `maxChars` characters.
Base64Plan planBase64(std::string_view text, size_t maxChars = size_t(1) << 20);
// Decodes one segment into out + segment.out; false on a character that is
// not base64.
bool decodeBase64Segment(std::string_view text, const Base64Segment& s, uint8_t* out);

}  // namespace tetvr::mesh
