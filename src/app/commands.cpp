#include "commands.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "meshreel/io/mesh_io.h"

namespace meshreel::app {

JobFn make_open_mesh_job(std::string path, std::optional<Unit> unit) {
  return [path = std::move(path), unit](const ProgressFn& progress) -> JobOutput {
    if (!report(progress, 0.0, "reading")) return {};
    ReadMeshParams params;
    params.units = unit;
    bool cancelled = false;
    // The reader polls this while parsing, so Cancel stops a large file half way.
    params.progress = [&](double f, std::string_view stage) {
      cancelled = !report(progress, 0.9 * f, stage);
      return !cancelled;
    };
    Expected<ImportedMesh> imported = read_mesh(path, params);
    if (cancelled) return {};
    if (!imported) return JobOutput{{}, imported.error(), {}};
    if (!report(progress, 0.95, "adding")) return {};

    auto shared = std::make_shared<ImportedMesh>(std::move(*imported));
    const Mesh& m = shared->mesh;
    char summary[256];
    std::snprintf(summary, sizeof summary, "%s: %lld vertices, %lld faces, %s%s in %s (%s)", path.c_str(),
                  static_cast<long long>(m.num_vertices()), static_cast<long long>(m.num_faces()),
                  m.has_uvs() ? "UVs, " : "", m.has_normals() ? "normals" : "no normals",
                  unit_name(shared->file_unit), shared->unit_was_guessed ? "guessed" : "given");
    JobOutput out;
    out.summary = summary;
    out.apply = [shared, path](Workspace& ws) {
      Asset a;
      a.name = std::filesystem::path(path).filename().string();
      a.source_path = path;
      a.format = shared->format;
      a.file_unit = shared->file_unit;
      a.unit_was_guessed = shared->unit_was_guessed;
      a.unit_guess = shared->guess;
      a.data = std::shared_ptr<const Mesh>(shared, &shared->mesh);  // aliasing: keeps the import alive
      ws.select(ws.add(std::move(a)));
    };
    report(progress, 1.0, "done");
    return out;
  };
}

uint64_t open_mesh(Jobs& jobs, const std::string& path, std::optional<Unit> unit) {
  return jobs.submit("Open " + std::filesystem::path(path).filename().string(), make_open_mesh_job(path, unit));
}

}  // namespace meshreel::app
