// io::BopScene on arbitrary scene files. The input is split at NUL bytes (JSON text has none):
// scene_camera.json [\0 scene_gt.json [\0 scene_gt_info.json]]; a part that is absent is not
// written. The scene's queries are exercised on whatever parsed.
#include "symfm6d/core/check.h"
#include "symfm6d/io/bop.h"

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace fs = std::filesystem;
  const std::string dir = symfm6d::fuzz::ScratchDir();
  const char* names[3] = {"scene_camera.json", "scene_gt.json", "scene_gt_info.json"};
  size_t begin = 0;
  for (int part = 0; part < 3; ++part) {
    const std::string path = dir + "/" + names[part];
    if (begin > size) {
      fs::remove(path);
      continue;
    }
    size_t end = begin;
    while (end < size && data[end] != 0) ++end;
    symfm6d::fuzz::WriteBytes(path, data + begin, end - begin);
    begin = end + 1;
  }
  try {
    const symfm6d::io::BopScene scene(dir, 0);
    for (int im_id : scene.ImageIds()) scene.image(im_id);
    scene.CheckObjectIds({1, 2, 3});
    const std::vector<int> posed = scene.ImagesWithCameraPoses();
    if (!posed.empty()) scene.Cam0FromCams(posed);
  } catch (const symfm6d::core::Error&) {
  }
  return 0;
}
