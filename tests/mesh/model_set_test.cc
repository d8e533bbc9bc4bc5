#include "symfm6d/mesh/model_set.h"

#include "symfm6d/core/check.h"
#include "symfm6d/mesh/builtin_objects.h"
#include "symfm6d/mesh/keypoints.h"
#include "symfm6d/mesh/mesh_io.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace symfm6d::mesh {
namespace {

namespace fs = std::filesystem;

TEST(ModelSet, WritesBopModelsKeypointsAndInfoAndReadsThemBack) {
  const fs::path dir =
      fs::temp_directory_path() / ("symfm6d_model_set_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  BuiltinOptions options;
  options.texture_size = 64;
  options.segments = 32;
  std::vector<ModelEntry> entries;
  for (const int id : {1, 13, 16}) {
    BuiltinObject object = BuiltinObjectById(id, options);
    entries.push_back({object.id, object.name, std::move(object.mesh), object.symmetry});
  }
  const auto infos = WriteModelSet(entries, dir.string());
  ASSERT_EQ(infos.size(), 3u);
  for (const char* file :
       {"models/obj_000001.ply", "models/obj_000001.png", "models/obj_000013.ply",
        "models/models_info.json", "kps/024_bowl_8_kps.txt", "kps/036_wood_block_corners.txt",
        "kps/002_master_chef_can_center.txt"}) {
    EXPECT_TRUE(fs::exists(dir / file)) << file;
  }
  const auto back = geometry::ReadBopModelsInfo((dir / "models" / "models_info.json").string());
  EXPECT_EQ(back.at(16).symmetry.discrete.size(), 7u);
  EXPECT_EQ(back.at(13).symmetry.continuous.size(), 1u);
  EXPECT_TRUE(back.at(1).symmetry.empty());

  // Read the BOP models back (mm → m) and discover the symmetries the files do not carry.
  std::vector<ModelEntry> read = ReadModelFolder((dir / "models").string(), 0.001);
  ASSERT_EQ(read.size(), 3u);
  EXPECT_EQ(read[1].id, 13);
  EXPECT_EQ(read[1].name, "obj_000013");
  EXPECT_NEAR(Diameter(read[1].mesh), Diameter(entries[1].mesh), 1e-6);
  EXPECT_TRUE(read[1].mesh.has_texture());
  ModelSetOptions discover;
  discover.discover_symmetries = true;
  const auto discovered = WriteModelSet(read, (dir / "again").string(), discover);
  EXPECT_EQ(discovered.at(13).symmetry.continuous.size(), 1u);
  EXPECT_EQ(discovered.at(16).symmetry.discrete.size(), 7u);
  EXPECT_TRUE(discovered.at(1).symmetry.empty());  // The label breaks the can's symmetry.
  fs::remove_all(dir);
}

TEST(ModelSet, BadFoldersAreErrors) {
  EXPECT_THROW(ReadModelFolder("/nonexistent/models"), core::Error);
  const fs::path dir =
      fs::temp_directory_path() / ("symfm6d_model_empty_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  try {
    ReadModelFolder(dir.string());
    FAIL() << "expected an error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find(dir.string()), std::string::npos);
  }
  std::vector<ModelEntry> none;
  EXPECT_THROW(WriteModelSet(none, dir.string()), core::Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace symfm6d::mesh
