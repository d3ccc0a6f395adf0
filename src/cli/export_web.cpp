#include "export_web.h"

#include <cctype>
#include <cstdint>
#include <filesystem>
#include <ostream>
#include <stdexcept>
#include <string_view>

#include "meshreel/io/atomic_file.h"
#include "web_assets.h"

namespace meshreel::cli {

namespace {

std::string_view asset(std::string_view path) {
  for (const WebAsset& a : web_assets()) {
    if (path == a.path) return a.bytes();
  }
  // The list is fixed at build time; a missing file is a build error, not a user's.
  throw std::logic_error("web player file missing from the build: " + std::string(path));
}

std::string base64(std::string_view in) {
  static constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t v =
        uint32_t(uint8_t(in[i])) << 16 | uint32_t(uint8_t(in[i + 1])) << 8 | uint8_t(in[i + 2]);
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(v >> s) & 63];
  }
  if (i < in.size()) {
    uint32_t v = uint32_t(uint8_t(in[i])) << 16;
    if (i + 1 < in.size()) v |= uint32_t(uint8_t(in[i + 1])) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < in.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string html_escape(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// A file name as a relative URL path: everything but unreserved characters percent-encoded, so that a take
// named "take #2.3ba" is not read as a fragment.
std::string url_path(std::string_view s) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (char c : s) {
    const auto u = uint8_t(c);
    if (std::isalnum(u) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += c;
    } else {
      out += '%';
      out += kHex[u >> 4];
      out += kHex[u & 15];
    }
  }
  return out;
}

void replace_once(std::string& s, std::string_view marker, std::string_view with) {
  const size_t at = s.find(marker);
  if (at == std::string::npos) throw std::logic_error("web/index.html lacks " + std::string(marker));
  s.replace(at, marker.size(), with);
}

// Inline script text must not contain "</script", which would end the element early; in JavaScript, "<\/"
// means the same as "</" wherever the sequence can legally occur (strings, regular expressions, comments).
std::string inline_script(std::string_view js) {
  std::string out(js);
  for (size_t at = 0; (at = out.find("</script", at)) != std::string::npos; at += 2)
    out.replace(at, 2, "<\\/");
  return out;
}

constexpr std::string_view kModuleTag = "<script type=\"module\" src=\"player.js\"></script>";
constexpr std::string_view kInlineMarker = "<!-- meshreel:inline -->";
constexpr std::string_view kConfigMarker = "<!-- meshreel:config -->";

std::string titled(std::string page, const WebTake& take) {
  replace_once(page, "<title>MeshReel player</title>",
               "<title>" + html_escape(take.name) + " - MeshReel player</title>");
  return page;
}

}  // namespace

std::string player_page(const WebTake& take) {
  std::string page = titled(std::string(asset("index.html")), take);
  // The worker runs from a Blob URL (a page opened from disk may not start one from a file), so it cannot
  // importScripts its decoders: they go first in its source (decode-worker.js then skips the import).
  const std::string worker = std::string(asset("vendor/meshoptimizer/meshopt_decoder.js")) + "\n" +
                             std::string(asset("vendor/fzstd/fzstd.js")) + "\n" +
                             std::string(asset("decode-worker.js"));
  std::string inlined;
  // fzstd's build carries no licence header, and MIT asks for the notice with every copy.
  inlined +=
      "<!-- Third-party code in this page: the meshoptimizer decoder and fzstd, inlined unchanged in the "
      "decoder worker below.\n\nmeshoptimizer " +
      std::string(asset("vendor/meshoptimizer/VERSION")) + "\n" +
      std::string(asset("vendor/meshoptimizer/LICENSE.md")) + "\n\nfzstd " +
      std::string(asset("vendor/fzstd/VERSION")) + "\n" + std::string(asset("vendor/fzstd/LICENSE")) +
      "\n-->\n";
  inlined += "<script type=\"application/octet-stream\" id=\"meshreel-worker-src\">" + base64(worker) +
             "</script>\n";
  inlined += "<script type=\"application/octet-stream\" id=\"meshreel-file\" data-name=\"" +
             html_escape(take.name) + "\">" + base64(take.bytes) + "</script>\n";
  if (!take.texture_bytes.empty()) {
    inlined += "<script type=\"application/octet-stream\" id=\"meshreel-texture\" data-name=\"" +
               html_escape(take.texture_name) + "\">" + base64(take.texture_bytes) + "</script>\n";
  }
  replace_once(page, kInlineMarker, inlined);
  replace_once(page, kModuleTag,
               "<script type=\"module\">\n" + inline_script(asset("player.js")) + "</script>");
  return page;
}

Status write_player_folder(const std::string& dir, const WebTake& take) {
  namespace fs = std::filesystem;
  for (const WebAsset& a : web_assets()) {
    if (take.name == a.path || (!take.texture_name.empty() && take.texture_name == a.path)) {
      return Error{dir + ": the take's file name '" + std::string(a.path) +
                   "' is one of the player's own files; rename it"};
    }
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Error{dir + ": cannot create the folder (" + ec.message() + ")"};
  auto write = [&](const std::string& rel, std::string_view bytes) -> Status {
    const fs::path path = fs::path(dir) / rel;
    fs::create_directories(path.parent_path(), ec);
    if (ec) return Error{path.parent_path().string() + ": cannot create the folder (" + ec.message() + ")"};
    return write_file_atomically(path.string(), [&](std::ostream& o) {
      o.write(bytes.data(), std::streamsize(bytes.size()));
      return Status::Ok();
    });
  };
  for (const WebAsset& a : web_assets()) {
    if (std::string_view(a.path) == "index.html") continue;
    if (Status st = write(a.path, a.bytes()); !st) return st;
  }
  // index.html plays the take beside it when opened without ?src.
  std::string config = "<meta name=\"meshreel-src\" content=\"" + html_escape(url_path(take.name)) + "\">";
  if (!take.texture_bytes.empty()) {
    config +=
        "\n<meta name=\"meshreel-texture\" content=\"" + html_escape(url_path(take.texture_name)) + "\">";
  }
  std::string index = titled(std::string(asset("index.html")), take);
  replace_once(index, kConfigMarker, config);
  if (Status st = write(take.name, take.bytes); !st) return st;
  if (!take.texture_bytes.empty()) {
    if (Status st = write(take.texture_name, take.texture_bytes); !st) return st;
  }
  // Last, so that a folder with an index.html is a complete one.
  return write("index.html", index);
}

}  // namespace meshreel::cli
