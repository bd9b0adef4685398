#pragma once
// Optional modules loaded on demand: the physics (Bullet) and the plotting (PLplot) live in small
// shared modules (libomnitune_physics.so, libomnitune_plot.so) that a program maps only when it
// first simulates or plots, so commands that do neither start without Bullet, PLplot and their
// dependency trees.
//
// Where a module is looked for, in order: the folder named by the environment variable
// OMNITUNE_MODULE_DIR if it is set (and only there), else the folder of the running executable
// (/proc/self/exe: the build tree, build/bin), else <that folder>/OMNITUNE_MODULE_RELDIR (the
// installed layout, <prefix>/lib/omnitune beside <prefix>/bin).

#include <string>

namespace omnitune::common {

/// The address of the exported `symbol` of module `name` (file lib<name>.so), loading the module
/// on first use (thread-safe; modules stay loaded). Throws std::runtime_error naming the module,
/// the folders searched and the loader's message when it cannot be found or lacks the symbol.
[[nodiscard]] void* ModuleSymbol(const std::string& name, const char* symbol);

}  // namespace omnitune::common
