// The error types of partgrasp (architecture.md §8).
//
// Every failure below bindings/ is an exception derived from partgrasp::Error; the CLI maps
// each type to an exit code. Messages name the file and the line or element that was wrong
// and what was expected, e.g. "cup.ply line 14: vertex 3: x is nan, expected a finite number".
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>

namespace partgrasp {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A file or stream is not what its format requires: truncated, wrong counts, bad tokens.
// `file` is the path as given; `line` is 1-based for text formats and 0 when the position is an
// element index or byte offset instead (then it is part of the message).
class ParseError : public Error {
 public:
  ParseError(std::string file, std::int64_t line, const std::string& what);
  const std::string& file() const { return file_; }
  std::int64_t line() const { return line_; }

 private:
  std::string file_;
  std::int64_t line_;
};

// Values that parse but are out of range: NaN, a negative radius, an unknown label, an empty
// cloud, mismatched array sizes.
class InvalidInput : public Error {
 public:
  using Error::Error;
};

// A backend or device that cannot run here: no EGL display, no Embree device, no GPU.
class Unavailable : public Error {
 public:
  using Error::Error;
};

// The request is valid but has no answer: no object of the category, no grasp, no path.
class NoSolution : public Error {
 public:
  using Error::Error;
};

}  // namespace partgrasp
