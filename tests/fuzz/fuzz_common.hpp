// Shared by the libFuzzer targets (tests/fuzz/CMakeLists.txt). A target feeds its bytes to one
// reader and accepts only the engine's documented errors: any other exception escapes and
// libFuzzer reports it as a crash (fsi-run would print a message without the path and value),
// as it does any sanitizer report.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace fuzz {

inline std::string text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// The most a fuzzed scene may allocate before it is refused (check_resources): the fuzzer runs
// thousands of inputs a second, and a scene of 10^7 particles that builds correctly finds nothing.
inline constexpr double kMaxSceneBytes = 16.0e6;

}  // namespace fuzz
