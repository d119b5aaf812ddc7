// Which build of the program is running: the FNV-1a 64 of the running executable's bytes
// (/proc/self/exe), so that two runs can tell whether the same code produced them. A rebuild
// of the same sources with the same compiler and flags gives the same bytes, hence the same
// identity; any change of the code, the compiler or the flags gives another. Written into
// checkpoint.json and summary.json; `fracture run --resume` compares it (oedometer_loading.cpp).
// Internal to pipeline/src.
#pragma once

#include <string>

namespace fracture::pipeline::detail {

// "exe-fnv1a-<16 hex digits>", or "unknown" where the executable cannot be read. Computed once
// per process (one read of the executable, tens of milliseconds for a test binary).
const std::string& build_identity();

// The compiler and the build type, for people: e.g. "g++ 12.2.0, assertions off".
std::string build_description();

} // namespace fracture::pipeline::detail
