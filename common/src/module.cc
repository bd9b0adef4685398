#include "omnitune/common/module.h"

#include "omnitune/common/input_check.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#ifndef OMNITUNE_MODULE_RELDIR
#define OMNITUNE_MODULE_RELDIR "../lib/omnitune"
#endif

namespace omnitune::common {

namespace {

std::vector<std::filesystem::path> SearchFolders() {
  const char* env = std::getenv("OMNITUNE_MODULE_DIR");
  if (env != nullptr && *env != '\0') return {std::filesystem::path(env)};
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const std::filesystem::path dir = exe.parent_path();
  return {dir, (dir / OMNITUNE_MODULE_RELDIR).lexically_normal()};
}

void* Open(const std::string& name) {
  const std::string file = "lib" + name + ".so";
  std::string searched;
  std::string last_error;
  for (const auto& dir : SearchFolders()) {
    const std::filesystem::path path = dir / file;
    searched += (searched.empty() ? "" : ", ") + dir.string();
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) continue;
    // RTLD_LOCAL: the module's symbols do not take part in the program's symbol lookup.
    void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle != nullptr) return handle;
    const char* why = dlerror();
    last_error = why != nullptr ? why : "unknown error";
  }
  // A folder the user named that does not hold the module is bad input (exit 2), not an
  // internal error; an installation without it is one.
  const char* env = std::getenv("OMNITUNE_MODULE_DIR");
  if (env != nullptr && *env != '\0') {
    throw std::invalid_argument(
        "OMNITUNE_MODULE_DIR='" + Excerpt(env) + "': " + file +
        (last_error.empty() ? std::string(" is not there") : " could not be loaded: " + Excerpt(last_error, 300)) +
        ", expected the folder that holds omnitune's modules (unset it to use the installed ones)");
  }
  throw std::runtime_error("module " + file + " could not be loaded (searched " +
                           (searched.empty() ? std::string("no folder") : searched) +
                           (last_error.empty() ? std::string(": not found") : "): " + last_error) +
                           "; set OMNITUNE_MODULE_DIR to the folder that holds it");
}

}  // namespace

void* ModuleSymbol(const std::string& name, const char* symbol) {
  static std::mutex mutex;
  static std::map<std::string, void*> handles;
  void* handle = nullptr;
  {
    const std::lock_guard<std::mutex> lock(mutex);
    auto it = handles.find(name);
    if (it == handles.end()) it = handles.emplace(name, Open(name)).first;
    handle = it->second;
  }
  dlerror();
  void* address = dlsym(handle, symbol);
  if (address == nullptr) {
    const char* why = dlerror();
    throw std::runtime_error("module lib" + name + ".so has no symbol " + symbol + ": " +
                             (why != nullptr ? why : "null address"));
  }
  return address;
}

}  // namespace omnitune::common
