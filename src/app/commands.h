// Commands the panels issue that need more than one Workspace call or a job. No ImGui, no GL: tested
// headless with the model library.
#pragma once

#include <optional>
#include <string>

#include "jobs.h"
#include "meshreel/units.h"
#include "workspace.h"

namespace meshreel::app {

// A job that reads a mesh file (OBJ, PLY, glTF) with meshreel::read_mesh on the worker and, on the UI
// thread, adds it to the workspace and selects it. `unit` overrides the guess.
JobFn make_open_mesh_job(std::string path, std::optional<Unit> unit = std::nullopt);

// Submits make_open_mesh_job; the job is named "Open <file name>".
uint64_t open_mesh(Jobs& jobs, const std::string& path, std::optional<Unit> unit = std::nullopt);

}  // namespace meshreel::app
