// .3ba of either layout: dispatch on v1's magic, and the header facts `meshreel info` prints.
#include "meshreel/io/three_ba.h"

#include <cstring>
#include <sstream>

#include "meshreel/codec_v1.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/legacy_3ba.h"

namespace meshreel {

Expected<CompressedAnimation> read_3ba(const std::string& path) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return bytes.error();
  if (is_v1(*bytes)) return decode_v1(*bytes, path);
  return parse_legacy_3ba(*bytes, path);
}

Expected<ThreeBaInfo> inspect_3ba(const std::string& path) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return bytes.error();
  ThreeBaInfo info;
  info.file_bytes = bytes->size();
  if (is_v1(*bytes)) {
    // Decoding checks every size and checksum; then the section table is read again for the listing.
    auto c = decode_v1(*bytes, path);
    if (!c) return c.error();
    info.format = ThreeBaFormat::V1;
    info.frames = c->pca.num_frames();
    info.vertices = c->pca.num_vertices();
    info.components = c->pca.num_components();
    info.triangles = c->topology.F.rows();
    info.uvs = c->topology.UV.rows();
    info.fps = c->fps;
    info.has_texture = !c->topology.material.texture_data.empty();
    size_t pos = 12;
    while (pos + 28 <= bytes->size()) {
      ThreeBaSection s;
      s.tag = bytes->substr(pos, 4);
      uint32_t flags;
      std::memcpy(&flags, bytes->data() + pos + 4, 4);
      std::memcpy(&s.raw_bytes, bytes->data() + pos + 8, 8);
      std::memcpy(&s.stored_bytes, bytes->data() + pos + 16, 8);
      s.zstd = flags == 1;
      if (s.tag == "HEAD" && s.stored_bytes >= 36) {
        float step;
        std::memcpy(&step, bytes->data() + pos + 28 + 32, 4);
        info.coefficient_step_mm = step;
        info.uv_bits = uint8_t((*bytes)[pos + 28 + 29]);
      }
      pos += 28 + size_t(s.stored_bytes);
      info.sections.push_back(s);
      if (s.tag == "END ") break;
    }
    return info;
  }
  auto c = parse_legacy_3ba(*bytes, path);
  if (!c) return c.error();
  info.format = ThreeBaFormat::Legacy;
  info.frames = c->pca.num_frames();
  info.vertices = c->pca.num_vertices();
  info.components = c->pca.num_components();
  info.triangles = c->topology.F.rows();
  info.uvs = c->topology.UV.rows();
  return info;
}

std::string describe_3ba(const ThreeBaInfo& i, int indent) {
  const std::string pad(size_t(indent), ' ');
  std::ostringstream s;
  s << pad << "kind        .3ba " << (i.format == ThreeBaFormat::V1 ? "version 1 (MeshReel)" : "legacy (thesis layout)") << "\n";
  s << pad << "frames      " << i.frames;
  if (i.fps > 0) s << " at " << i.fps << " fps";
  s << "\n" << pad << "vertices    " << i.vertices << "\n";
  s << pad << "components  " << i.components << "\n";
  s << pad << "triangles   " << i.triangles << "\n";
  s << pad << "uvs         " << i.uvs << "\n";
  s << pad << "units       " << i.units << "\n";
  s << pad << "file        " << i.file_bytes << " bytes, " << i.bpfv() << " bits per frame per vertex\n";
  if (i.format == ThreeBaFormat::V1) {
    s << pad << "quantisation coefficient step " << i.coefficient_step_mm << " mm, UVs " << i.uv_bits << " bits\n";
    s << pad << "texture     " << (i.has_texture ? "embedded" : "none") << "\n";
    s << pad << "sections   ";
    for (const ThreeBaSection& sec : i.sections) {
      s << " " << sec.tag << "(" << sec.stored_bytes << (sec.zstd ? " zstd" : "") << ")";
    }
    s << "\n";
  }
  return s.str();
}

}  // namespace meshreel
