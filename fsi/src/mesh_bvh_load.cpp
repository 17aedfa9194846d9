// Finds and loads the module of mesh_bvh.hpp. It is never unloaded: trees it built live as long
// as their meshes' queries, to the end of the process if need be.
#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "mesh_bvh.hpp"

namespace fsi::internal {

namespace {

// The directories of the program or shared library that holds this code, and of the running
// program (for the program itself dladdr may give the name it was started by, relative to a
// directory it has since left).
std::vector<std::string> own_directories() {
  std::vector<std::string> dirs;
  std::error_code ec;
  Dl_info info{};
  if (dladdr(reinterpret_cast<void*>(&bvh_module_name), &info) != 0 && info.dli_fname && *info.dli_fname) {
    const std::filesystem::path p = std::filesystem::canonical(info.dli_fname, ec);
    if (!ec) dirs.push_back(p.parent_path().string());
  }
  const std::filesystem::path exe = std::filesystem::canonical("/proc/self/exe", ec);
  if (!ec && (dirs.empty() || dirs.front() != exe.parent_path().string())) dirs.push_back(exe.parent_path().string());
  return dirs;
}

std::vector<std::string> search_paths() {
  std::vector<std::string> paths;
  if (const char* env = std::getenv("SPHFSI_MESH_BVH"); env && *env) paths.emplace_back(env);
#ifdef SPHFSI_MESH_BVH_BUILD_PATH
  paths.emplace_back(SPHFSI_MESH_BVH_BUILD_PATH);
#endif
  paths.emplace_back(bvh_module_name());
  for (const std::string& dir : own_directories()) {
    paths.push_back(dir + "/" + bvh_module_name());
    paths.push_back(dir + "/" SPHFSI_BIN_TO_LIB "/" + bvh_module_name());
  }
  return paths;
}

}  // namespace

const char* bvh_module_name() { return SPHFSI_MESH_BVH_NAME; }

const BvhApi* load_bvh_module(const std::vector<std::string>& paths, std::string& why) {
  why.clear();
  for (const std::string& path : paths) {
    // A bare name is searched for as the dynamic linker does; a path must exist.
    if (path.find('/') != std::string::npos && !std::filesystem::exists(path)) {
      why += "  " + path + ": no such file\n";
      continue;
    }
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) {
      const char* e = dlerror();
      why += "  " + path + ": " + (e ? e : "dlopen failed") + "\n";
      continue;
    }
    using Entry = const BvhApi* (*)(int, std::size_t);
    const auto entry = reinterpret_cast<Entry>(dlsym(handle, "sphfsi_mesh_bvh_api"));
    const BvhApi* api = entry ? entry(kBvhAbi, sizeof(rigid::TriangleMesh)) : nullptr;
    if (api) return api;
    why += "  " + path + (entry ? ": built for another version of the engine\n" : ": has no sphfsi_mesh_bvh_api\n");
    dlclose(handle);
  }
  return nullptr;
}

const BvhApi& bvh_api() {
  static const BvhApi* const api = [] {
    std::string why;
    const BvhApi* a = load_bvh_module(search_paths(), why);
    if (!a)
      throw std::runtime_error(std::string("mesh queries (markers sampled on a mesh, a mesh body's overlap test) need "
                                           "the module ") +
                               bvh_module_name() + " (FCL's bounding-volume tree), and none loaded:\n" + why +
                               "set SPHFSI_MESH_BVH to the module's path");
    return a;
  }();
  return *api;
}

}  // namespace fsi::internal
