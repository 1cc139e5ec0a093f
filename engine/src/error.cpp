#include "partgrasp/engine/error.hpp"

namespace partgrasp {

static std::string locate(const std::string& file, std::int64_t line, const std::string& what) {
  std::string msg = file;
  if (line > 0) msg += " line " + std::to_string(line);
  return msg + ": " + what;
}

ParseError::ParseError(std::string file, std::int64_t line, const std::string& what)
    : Error(locate(file, line, what)), file_(std::move(file)), line_(line) {}

}  // namespace partgrasp
