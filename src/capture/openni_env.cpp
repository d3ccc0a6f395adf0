// The private OpenNI2 driver folder and the re-exec that makes libOpenNI2 load from it.
//
// Why a re-exec and not dlopen: OpenNI2 finds drivers next to the libOpenNI2.so.0 the process loaded, and the
// capture layer links libOpenNI2 (the C++ API in OpenNI.h is inline over the C functions), so the system copy is
// mapped before main() runs. dlopen("<private>/libOpenNI2.so.0") then returns that same, already-loaded library
// (same soname), whose driver folder stays the system one. Starting the process again with LD_LIBRARY_PATH
// naming the private folder makes the loader map the library through the symlink there, so OpenNI2 looks in
// <private>/OpenNI2/Drivers.
#include <dlfcn.h>
#include <unistd.h>

#include <OniCAPI.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>

#include "meshreel/capture/depth_source.h"

namespace meshreel::capture {

namespace fs = std::filesystem;

namespace {

constexpr const char* kReexecEnv = "MESHREEL_OPENNI_REEXEC";

// The libOpenNI2.so.0 this process mapped, as the loader named it (a symlink path when loaded through one).
std::string loaded_openni_path() {
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&oniInitialize), &info) == 0 || !info.dli_fname) return "";
  return info.dli_fname;
}

// Points `link` at `target`, replacing what is there, atomically (concurrent runs may race on the folder).
Status relink(const fs::path& target, const fs::path& link) {
  std::error_code ec;
  if (fs::is_symlink(link, ec) && fs::read_symlink(link, ec) == target) return Status::Ok();
  const fs::path tmp = link.string() + ".tmp" + std::to_string(::getpid());
  fs::remove(tmp, ec);
  fs::create_symlink(target, tmp, ec);
  if (ec) return Error{tmp.string() + ": cannot create symlink: " + ec.message()};
  fs::rename(tmp, link, ec);
  if (ec) return Error{link.string() + ": cannot replace: " + ec.message()};
  return Status::Ok();
}

}  // namespace

std::string virtual_driver_path() {
  if (const char* p = std::getenv("MESHREEL_VIRTUAL_DRIVER"); p && *p) return p;
  return MESHREEL_VIRTUAL_DRIVER_PATH;
}

Expected<std::string> private_openni_dir() {
  std::error_code ec;
  const std::string loaded = loaded_openni_path();
  if (loaded.empty()) return Error{"cannot find the loaded libOpenNI2.so.0 (dladdr failed)"};
  const fs::path system_lib = fs::canonical(loaded, ec);
  if (ec) return Error{loaded + ": " + ec.message()};
  const fs::path driver = virtual_driver_path();
  if (!fs::is_regular_file(driver, ec)) return Error{driver.string() + ": the virtual OpenNI2 driver is not built"};
  fs::path dir;
  if (const char* p = std::getenv("MESHREEL_OPENNI_DIR"); p && *p) {
    dir = p;
  } else {
    const char* base = std::getenv("XDG_RUNTIME_DIR");
    // One folder per driver build, so two checkouts do not fight over the same links.
    const size_t h = std::hash<std::string>{}(fs::canonical(driver, ec).string());
    dir = fs::path(base && *base ? base : "/tmp") /
          ("meshreel-openni2-" + std::to_string(::getuid()) + "-" + std::to_string(h % 1000000007u));
  }
  const fs::path drivers = dir / "OpenNI2" / "Drivers";
  fs::create_directories(drivers, ec);
  if (ec) return Error{drivers.string() + ": cannot create: " + ec.message()};
  if (Status st = relink(system_lib, dir / "libOpenNI2.so.0"); !st) return st.error();
  // The system drivers, except DummyDevice (its stop() does not join its thread; nothing here needs it).
  const fs::path system_drivers = system_lib.parent_path() / "OpenNI2" / "Drivers";
  for (const auto& e : fs::directory_iterator(system_drivers, ec)) {
    const std::string name = e.path().filename().string();
    if (name.size() < 6 || name.compare(name.size() - 5, 5, ".so.0") != 0 || name.rfind("lib", 0) != 0) continue;
    if (name == "libDummyDevice.so.0") continue;
    if (Status st = relink(fs::canonical(e.path(), ec), drivers / name); !st) return st.error();
  }
  if (Status st = relink(fs::canonical(driver, ec), drivers / "libMeshReelVirtual.so.0"); !st) return st.error();
  return dir.string();
}

bool virtual_driver_available() {
  const std::string loaded = loaded_openni_path();
  if (loaded.empty()) return false;
  std::error_code ec;
  return fs::exists(fs::path(loaded).parent_path() / "OpenNI2" / "Drivers" / "libMeshReelVirtual.so.0", ec);
}

Status reexec_with_private_openni(int argc, char** argv) {
  (void)argc;
  if (const char* done = std::getenv(kReexecEnv); done && std::strcmp(done, "1") == 0) return Status::Ok();
  if (virtual_driver_available()) return Status::Ok();
  auto dir = private_openni_dir();
  if (!dir) return dir.error();
  std::string path = *dir;
  if (const char* old = std::getenv("LD_LIBRARY_PATH"); old && *old) path += std::string(":") + old;
  ::setenv("LD_LIBRARY_PATH", path.c_str(), 1);
  ::setenv(kReexecEnv, "1", 1);
  ::execv("/proc/self/exe", argv);
  return Error{std::string("cannot re-execute with the private OpenNI2 folder: ") + std::strerror(errno)};
}

}  // namespace meshreel::capture
