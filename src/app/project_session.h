// The workbench's side of project files (core: meshreel/io/project.h): the asset store mapped to a Project
// and back, the recent-projects list, where an untitled session's recovery copy lives, and the background
// saver that Save, Save as and the autosave share. No ImGui, no GL: the app tests drive it headless.
//
// Saving takes a snapshot on the UI thread (cheap: assets hold shared_ptr<const> data, so a snapshot copies
// pointers, not meshes) and writes it on the saver's own thread, not the job worker's, so a save never waits
// behind a long tracking job and a job never waits behind a save.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "meshreel/io/project.h"
#include "workspace.h"

namespace meshreel::app {

struct SnapshotParams {
  // Takes read from a recording the app can read again (TakeGeneration) are kept by reference, the
  // recording's path, unless this is set: a 300-frame take is hundreds of MB of points.
  bool embed_takes = false;
};

// The store as a project: every asset with its data, unit, visibility, colouring, frame and what the tabs
// show about it (registration and tracking figures, compression info), plus `settings` (the panels'
// parameters). Not kept: undo history, a registration's before-state and photo-set verdicts (check again).
Project snapshot_project(const Workspace& workspace, const nlohmann::json& settings, const SnapshotParams& params = {});

// What opening a project gives the app: the assets to add (in order), the selected one's index, the takes to
// make again from their recordings (their asset holds no frames until that job lands), and messages for the
// log (a recording that moved, a compressed animation that does not decode).
struct RestoredProject {
  std::vector<Asset> assets;
  std::optional<size_t> selected;
  // One recording to read again, and the assets its frames go to: take assets (as their data) and
  // animations tracked from it (as their tracked take, the scans Play shows beside them).
  struct Regenerate {
    TakeGeneration generation;
    std::vector<size_t> take_assets;
    std::vector<size_t> tracked_by;
  };
  std::vector<Regenerate> regenerate;
  std::vector<std::string> warnings;
  nlohmann::json settings;
};
RestoredProject restore_project(const Project& project);

// Where an untitled session's recovery copy goes: $XDG_STATE_HOME/meshreel/untitled.mrproj.recovery
// (~/.local/state/... without it). A saved project's is recovery_path(project) beside it.
std::string untitled_recovery_path();
// True when `recovery` holds a readable manifest that is newer than `project`'s (or there is no project).
bool recovery_is_newer(const std::string& recovery, const std::string& project);
// Removes a recovery copy (a folder holding only a project); false when something else is there.
bool remove_recovery(const std::string& recovery);

// Recently saved or opened projects, newest first: $XDG_CONFIG_HOME/meshreel/recent-projects.json
// (~/.config/...), at most kMaxRecent, written atomically.
inline constexpr size_t kMaxRecent = 10;
std::vector<std::string> recent_projects();
void note_recent_project(const std::string& path);

// One save at a time on its own thread. start() takes the snapshot and the workspace's change count it was
// taken at; poll() hands back finished saves on the UI thread.
class ProjectSaver {
 public:
  ProjectSaver() = default;
  ~ProjectSaver();  // waits for a running save (a save is never abandoned half-way by the app's exit)
  ProjectSaver(const ProjectSaver&) = delete;
  ProjectSaver& operator=(const ProjectSaver&) = delete;

  struct Done {
    bool autosave = false;
    std::string dir;
    uint64_t change_count = 0;  // the workspace's change count the snapshot was taken at
    Expected<ProjectSaveResult> result = Error{"not run"};
  };
  // False (and nothing starts) while a save runs.
  bool start(Project project, std::string dir, bool autosave, uint64_t change_count, bool embed_takes = false);
  bool busy() const { return busy_.load(); }
  bool busy_autosaving() const { return busy_.load() && autosave_.load(); }
  double fraction() const { return fraction_.load(); }
  void cancel() { cancel_.store(true); }
  std::optional<Done> poll();
  void wait();  // until the running save (if any) has finished; poll() then returns it

 private:
  std::thread thread_;
  std::atomic<bool> busy_{false}, autosave_{false}, cancel_{false};
  std::atomic<double> fraction_{0.0};
  std::mutex mutex_;
  std::optional<Done> done_;
};

}  // namespace meshreel::app
