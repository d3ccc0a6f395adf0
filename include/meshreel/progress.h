// Progress reporting for long operations: the callee calls it with a fraction in [0, 1] and a short stage
// name; a false return asks the callee to stop as soon as it safely can (cancellation).
#pragma once

#include <functional>
#include <string_view>

namespace meshreel {

using ProgressFn = std::function<bool(double fraction, std::string_view stage)>;

// Calls `fn` when it is set; true (go on) when it is not.
inline bool report(const ProgressFn& fn, double fraction, std::string_view stage) {
  return fn ? fn(fraction, stage) : true;
}

}  // namespace meshreel
