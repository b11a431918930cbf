#include "mesh/base64.hpp"

#include <openssl/evp.h>

#include <algorithm>
#include <cstring>
#include <string>

namespace tetvr::mesh {
namespace {

// Whole groups of four characters, no padding, cut into segments.
void addGroups(Base64Plan& plan, size_t begin, size_t end, size_t maxChars) {
  maxChars = std::max<size_t>(4, maxChars / 4 * 4);
  for (size_t b = begin; b < end; b += maxChars) {
    const size_t e = std::min(end, b + maxChars);
    plan.segments.push_back({b, e, plan.bytes, (e - b) / 4 * 3});
    plan.bytes += (e - b) / 4 * 3;
  }
}

}  // namespace

Base64Plan planBase64(std::string_view text, size_t maxChars) {
  Base64Plan plan;
  size_t pos = 0;
  const size_t n = text.size();
  while (pos < n) {
    const size_t eq = text.find('=', pos);
    if (eq == std::string_view::npos) {
      // The last chunk, unpadded: a tail of 2 or 3 characters still holds 1 or 2 bytes.
      const size_t full = pos + (n - pos) / 4 * 4;
      addGroups(plan, pos, full, maxChars);
      const size_t rest = n - full;
      if (rest == 1) {
        plan.badAt = full;
        return plan;
      }
      if (rest > 1) {
        plan.segments.push_back({full, n, plan.bytes, rest - 1});
        plan.bytes += rest - 1;
      }
      break;
    }
    // The group holding the first '=' ends the chunk: "xx==" or "xxx=".
    const size_t group = pos + (eq - pos) / 4 * 4, at = eq - group;
    size_t pad = 0;
    if (at == 3) pad = 1;
    else if (at == 2 && eq + 1 < n && text[eq + 1] == '=') pad = 2;
    if (!pad || group + 4 > n) {
      plan.badAt = eq;
      return plan;
    }
    addGroups(plan, pos, group, maxChars);
    plan.segments.push_back({group, group + 4, plan.bytes, 3 - pad});
    plan.bytes += 3 - pad;
    pos = group + 4;
  }
  return plan;
}

bool decodeBase64Segment(std::string_view text, const Base64Segment& s, uint8_t* out) {
  const size_t len = s.textEnd - s.textBegin;
  const auto* in = reinterpret_cast<const unsigned char*>(text.data() + s.textBegin);
  if (len % 4 == 0 && s.bytes == len / 4 * 3) {
    // EVP_DecodeBlock drops trailing characters it takes for line ends or
    // "-----" markers: a short count means one was there.
    return EVP_DecodeBlock(out + s.out, in, int(len)) == int(s.bytes);
  }
  // A padded last group, or an unpadded tail (padded here).
  unsigned char group[4] = {'=', '=', '=', '='}, bytes[3];
  std::memcpy(group, in, std::min<size_t>(len, 4));
  if (EVP_DecodeBlock(bytes, group, 4) != 3) return false;
  std::memcpy(out + s.out, bytes, s.bytes);
  return true;
}

}  // namespace tetvr::mesh
