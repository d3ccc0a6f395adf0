// Writers never destroy an existing file when they fail: they write `path.tmp-XXXX` beside it and rename
// it over the target only after every byte is written and flushed.
#pragma once

#include <functional>
#include <ostream>
#include <string>

#include "meshreel/status.h"

namespace meshreel {

// Calls `write(stream)`; on success (stream good and `write` returned ok) renames the temporary file onto
// `path`; otherwise removes it and leaves `path` as it was.
Status write_file_atomically(const std::string& path, const std::function<Status(std::ostream&)>& write,
                             bool binary = true);

// Reads a whole file into memory, refusing files larger than `max_bytes`.
Expected<std::string> read_file_bytes(const std::string& path, size_t max_bytes = size_t(4) << 30);

}  // namespace meshreel
