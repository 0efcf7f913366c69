// Files that readers never see half-written: write to "<path>.tmp.<pid>", flush, rename.
#pragma once

#include <functional>
#include <ostream>
#include <string>

namespace nbv {

// Calls `write` with a stream to a temporary file beside `path`, then renames it over `path`.
// On any failure the temporary is removed, `path` is untouched, and std::runtime_error says why.
void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

// Same, for writers that need a file name (e.g. libraries that open the file themselves).
void writeFileAtomicallyVia(const std::string& path,
                            const std::function<void(const std::string& tmp_path)>& write);

}  // namespace nbv
