#include "symfm6d/core/check.h"

#include <cstring>

namespace symfm6d::core::internal {

void ThrowCheckFailure(const char* condition,
                       const char* file,
                       int line,
                       const std::string& message) {
  // Keep only the path below the repository's symfm6d/ folder.
  const char* short_file = std::strstr(file, "symfm6d/");
  if (short_file == nullptr) short_file = file;
  std::ostringstream stream;
  stream << message;
  if (message.empty() && condition != nullptr) stream << "check failed: " << condition;
  stream << " [" << short_file << ":" << line << "]";
  throw Error(stream.str());
}

}  // namespace symfm6d::core::internal
