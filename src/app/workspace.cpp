#include "workspace.h"

#include <algorithm>

namespace meshreel::app {

const char* asset_kind_name(AssetKind kind) {
  switch (kind) {
    case AssetKind::Mesh: return "mesh";
    case AssetKind::PointCloud: return "point cloud";
    case AssetKind::Take: return "take";
    case AssetKind::Animation: return "animation";
  }
  return "?";
}

const char* asset_frame_text(AssetFrame frame) {
  switch (frame) {
    case AssetFrame::Model: return "its own (model)";
    case AssetFrame::DepthCamera: return "a depth camera's, shown turned upright (180 deg about x)";
  }
  return "?";
}

const Mesh* Asset::mesh() const {
  if (auto* m = std::get_if<std::shared_ptr<const Mesh>>(&data)) return m->get();
  if (auto* a = std::get_if<std::shared_ptr<const Animation>>(&data)) return *a ? &(*a)->topology : nullptr;
  return nullptr;
}

const PointCloud* Asset::point_cloud() const {
  auto* p = std::get_if<std::shared_ptr<const PointCloud>>(&data);
  return p ? p->get() : nullptr;
}

const Animation* Asset::animation() const {
  auto* p = std::get_if<std::shared_ptr<const Animation>>(&data);
  return p ? p->get() : nullptr;
}

const TakeFrames* Asset::take() const {
  auto* p = std::get_if<std::shared_ptr<const TakeFrames>>(&data);
  return p ? p->get() : nullptr;
}

AssetStats asset_stats(const Asset& asset) {
  AssetStats s;
  if (const Mesh* m = asset.mesh()) {
    s.vertices = m->num_vertices();
    s.faces = m->num_faces();
    s.uvs = m->has_uvs() ? m->UV.rows() : 0;
    s.has_normals = m->has_normals();
    s.has_colors = m->has_colors();
    s.has_scalar = m->has_scalar();
    s.box = bounding_box(m->V);
  } else if (const PointCloud* c = asset.point_cloud()) {
    s.vertices = c->size();
    s.has_normals = c->has_normals();
    s.has_colors = c->has_colors();
    s.has_scalar = c->has_confidence();
    s.box = bounding_box(c->P);
  } else if (const TakeFrames* t = asset.take(); t && !t->frames.empty()) {
    // Counts of the first frame; the box holds every frame.
    s.frames = static_cast<int64_t>(t->frames.size());
    const PointCloud& first = *t->frames.front();
    s.vertices = first.size();
    s.has_normals = first.has_normals();
    s.has_colors = first.has_colors();
    for (const auto& f : t->frames) s.box.extend(bounding_box(f->P));
  }
  if (const Animation* a = asset.animation()) s.frames = a->num_frames();
  return s;
}

uint64_t Workspace::add(Asset asset) {
  asset.id = next_id_++;
  asset.revision = next_revision_++;
  asset.name = unique_name(asset.name.empty() ? std::string("asset") : asset.name);
  assets_.push_back(std::move(asset));
  ++structure_revision_;
  return assets_.back().id;
}

bool Workspace::remove(uint64_t id) {
  auto it = std::find_if(assets_.begin(), assets_.end(), [&](const Asset& a) { return a.id == id; });
  if (it == assets_.end()) return false;
  assets_.erase(it);
  if (selected_ == id) selected_.reset();
  ++structure_revision_;
  return true;
}

void Workspace::clear() {
  assets_.clear();
  selected_.reset();
  ++structure_revision_;
}

const Asset* Workspace::find(uint64_t id) const {
  for (const Asset& a : assets_) {
    if (a.id == id) return &a;
  }
  return nullptr;
}

Asset* Workspace::find_mutable(uint64_t id) { return const_cast<Asset*>(std::as_const(*this).find(id)); }

bool Workspace::set_data(uint64_t id, AssetData data) {
  Asset* a = find_mutable(id);
  if (!a) return false;
  a->data = std::move(data);
  a->revision = next_revision_++;
  return true;
}

bool Workspace::apply_edit(uint64_t id, AssetData data, std::string label) {
  Asset* a = find_mutable(id);
  if (!a) return false;
  a->undo.push_back({std::move(label), std::move(a->data)});
  if (a->undo.size() > kMaxUndo) a->undo.erase(a->undo.begin());
  a->redo.clear();
  a->data = std::move(data);
  a->revision = next_revision_++;
  return true;
}

std::optional<std::string> Workspace::step_edit(uint64_t id, bool forward) {
  // Undo and redo are one move: the newest edit of one list swaps its data with the asset's and goes onto
  // the other list.
  Asset* a = find_mutable(id);
  if (!a) return std::nullopt;
  std::vector<Asset::Edit>& from = forward ? a->redo : a->undo;
  std::vector<Asset::Edit>& to = forward ? a->undo : a->redo;
  if (from.empty()) return std::nullopt;
  Asset::Edit e = std::move(from.back());
  from.pop_back();
  to.push_back({e.label, std::move(a->data)});
  a->data = std::move(e.data);
  a->revision = next_revision_++;
  return e.label;
}

std::optional<std::string> Workspace::undo(uint64_t id) { return step_edit(id, false); }
std::optional<std::string> Workspace::redo(uint64_t id) { return step_edit(id, true); }

bool Workspace::set_visible(uint64_t id, bool visible) {
  Asset* a = find_mutable(id);
  if (!a) return false;
  a->visible = visible;
  ++changes_;
  return true;
}

bool Workspace::set_tracked_take(uint64_t id, std::shared_ptr<const TakeFrames> take) {
  Asset* a = find_mutable(id);
  if (!a) return false;
  a->tracked_take = std::move(take);
  ++changes_;
  return true;
}

bool Workspace::set_coloring(uint64_t id, Coloring coloring) {
  Asset* a = find_mutable(id);
  if (!a) return false;
  a->coloring = coloring;
  ++changes_;
  return true;
}

bool Workspace::set_registration(uint64_t id, std::shared_ptr<const RegistrationInfo> info) {
  Asset* a = find_mutable(id);
  if (!a) return false;
  a->registration = std::move(info);
  ++changes_;
  return true;
}

bool Workspace::set_file_unit(uint64_t id, Unit unit) {
  Asset* a = find_mutable(id);
  if (!a) return false;
  const float ratio = static_cast<float>(mm_per_unit(unit) / mm_per_unit(a->file_unit));
  a->file_unit = unit;
  a->unit_was_guessed = false;
  ++changes_;
  if (ratio == 1.0f) return true;
  // Copy, scale, swap: a job may still hold the old data.
  if (auto* m = std::get_if<std::shared_ptr<const Mesh>>(&a->data); m && *m) {
    auto scaled = std::make_shared<Mesh>(**m);
    scale_mesh(*scaled, ratio);
    a->data = std::shared_ptr<const Mesh>(std::move(scaled));
  } else if (auto* c = std::get_if<std::shared_ptr<const PointCloud>>(&a->data); c && *c) {
    auto scaled = std::make_shared<PointCloud>(**c);
    scaled->P *= ratio;
    a->data = std::shared_ptr<const PointCloud>(std::move(scaled));
  } else if (auto* an = std::get_if<std::shared_ptr<const Animation>>(&a->data); an && *an) {
    auto scaled = std::make_shared<Animation>(**an);
    scale_mesh(scaled->topology, ratio);
    for (MatrixX3f& f : scaled->frames) f *= ratio;
    a->data = std::shared_ptr<const Animation>(std::move(scaled));
  }
  a->revision = next_revision_++;
  return true;
}

void Workspace::select(std::optional<uint64_t> id) {
  if (id && !find(*id)) id.reset();
  selected_ = id;
}

AlignedBox3 Workspace::visible_bounds() const {
  AlignedBox3 all;
  for (const Asset& a : assets_) {
    if (!a.visible) continue;
    all.extend(asset_stats(a).box);
  }
  return all;
}

std::string Workspace::unique_name(const std::string& wanted) const {
  auto taken = [&](const std::string& n) {
    return std::any_of(assets_.begin(), assets_.end(), [&](const Asset& a) { return a.name == n; });
  };
  if (!taken(wanted)) return wanted;
  for (int k = 2;; ++k) {
    std::string candidate = wanted + " (" + std::to_string(k) + ")";
    if (!taken(candidate)) return candidate;
  }
}

}  // namespace meshreel::app
