// libFuzzer harness: MeshReel project folders (io/project.h). An input is the manifest (project.json), then
// up to three blobs cut at kPartSeparator, written as data/fuzz.blob, data/fuzz-2.blob and data/fuzz-3.blob
// (the seeds' manifests name those). Checksums and content hashes are not verified on the first read, so a
// mutated blob reaches the parser; inspect_project and a verifying read run on the same folder.
#include "fuzz_support.h"
#include "meshreel/io/project.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  static const char* const kBlobs[] = {"p.mrproj/data/fuzz.blob", "p.mrproj/data/fuzz-2.blob",
                                       "p.mrproj/data/fuzz-3.blob"};
  static const bool made = [] {
    std::error_code ec;
    std::filesystem::create_directories(fuzz::scratch_dir() / "p.mrproj" / "data", ec);
    return true;
  }();
  (void)made;
  const auto parts = fuzz::split_parts(data, size, 4);
  fuzz::write_file("p.mrproj/project.json", parts[0]);
  for (size_t i = 0; i < 3; ++i) {
    if (i + 1 < parts.size())
      fuzz::write_file(kBlobs[i], parts[i + 1]);
    else
      fuzz::remove_file(kBlobs[i]);
  }
  const std::string dir = (fuzz::scratch_dir() / "p.mrproj").string();
  ProjectReadParams unverified;
  unverified.verify_checksums = false;
  auto project = read_project(dir, unverified);
  if (project) {
    for (const ProjectAsset& a : project->assets)
      if (a.mesh) (void)a.mesh->V.rows();
  }
  auto info = inspect_project(dir);
  if (info) (void)describe_project(*info);
  (void)read_project(dir);
  return 0;
}
