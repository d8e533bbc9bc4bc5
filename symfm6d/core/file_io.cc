#include "symfm6d/core/file_io.h"

#include "symfm6d/core/check.h"

#include <filesystem>
#include <fstream>

namespace symfm6d::core {

void WriteFileAtomic(const std::string& path, const std::string& content) {
  namespace fs = std::filesystem;
  const std::string tmp = path + ".tmp";
  {
    std::ofstream file(tmp, std::ios::binary | std::ios::trunc);
    SYMFM6D_CHECK(file.good(), path, ": cannot open ", tmp, " for writing");
    file.write(content.data(), static_cast<std::streamsize>(content.size()));
    file.flush();
    if (!file.good()) {
      file.close();
      fs::remove(tmp);
      SYMFM6D_THROW(path, ": writing ", tmp, " failed (disk full?)");
    }
  }
  std::error_code error;
  fs::rename(tmp, path, error);
  if (error) {
    fs::remove(tmp);
    SYMFM6D_THROW(path, ": cannot rename ", tmp, " (", error.message(), ")");
  }
}

}  // namespace symfm6d::core
