// Numbers on the demos' command lines, read whole: "--relax abc", "--dx 0.01x" or "--end nan" is
// refused with the option, the value and what was expected (std::stod alone says "stod", reads
// "0.01x" as 0.01, and takes "inf" and "nan").
#pragma once

#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace cases {

// The value after option argv[i] (i is moved onto it), or std::invalid_argument naming the
// option when the command line ends there.
inline std::string option_value(int argc, char** argv, int& i) {
  if (i + 1 >= argc) throw std::invalid_argument(std::string(argv[i]) + " needs a value");
  return argv[++i];
}

inline double number_arg(const std::string& option, const std::string& value) {
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(value.c_str(), &end);
  if (value.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(x))
    throw std::invalid_argument(option + " needs a finite number, got '" + value + "'");
  return x;
}

inline long long integer_arg(const std::string& option, const std::string& value) {
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(value.c_str(), &end, 10);
  if (value.empty() || *end != '\0' || errno == ERANGE)
    throw std::invalid_argument(option + " needs an integer, got '" + value + "'");
  return x;
}

inline int int_arg(const std::string& option, const std::string& value) {
  const long long x = integer_arg(option, value);
  if (x < INT_MIN || x > INT_MAX)
    throw std::invalid_argument(option + " needs an integer within the range of int, got '" + value + "'");
  return static_cast<int>(x);
}

}  // namespace cases
