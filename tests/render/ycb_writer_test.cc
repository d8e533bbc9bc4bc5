// The YCB-Video and MV-YCB writers: class label images, the MV-YCB depth range and camera, and
// scene folders that appear only when complete. Their files are read back by the real readers in
// tests/data/frame_source_test.cc.
#include "symfm6d/render/ycb_writer.h"

#include "symfm6d/core/check.h"
#include "symfm6d/io/mvycb.h"
#include "symfm6d/mesh/builtin_objects.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tests/render/render_test_util.h"

namespace symfm6d::render {
namespace {

namespace fs = std::filesystem;

std::vector<CatalogueObject> Catalogue() {
  mesh::BuiltinOptions options;
  options.segments = 16;
  options.texture_size = 32;
  std::vector<CatalogueObject> objects;
  for (int id : {2, 13}) {
    mesh::BuiltinObject object = mesh::BuiltinObjectById(id, options);
    objects.push_back(MakeCatalogueObject(object.id, object.name, std::move(object.mesh),
                                          std::move(object.symmetry)));
  }
  return objects;
}

SyntheticScene Scene(const std::vector<CatalogueObject>& catalogue, double distance_m) {
  SceneOptions options;
  const geometry::PinholeCamera camera = io::SymMovCamCamera();
  options.fx = camera.fx, options.fy = camera.fy, options.cx = camera.cx, options.cy = camera.cy;
  options.rig.type = RigType::kSymMovCam;
  options.rig.min_distance_m = distance_m;
  options.rig.max_distance_m = distance_m;
  options.placement.objects_min = 2;
  options.placement.objects_max = 2;
  options.placement.area_x = 0.3;
  options.placement.area_y = 0.3;
  return GenerateScene(catalogue, MakeSceneAssets(options), options, 4);
}

TEST(YcbWriter, ClassLabelsHoldTheObjectIdOfEveryRenderedPixel) {
  const std::vector<CatalogueObject> catalogue = Catalogue();
  const SyntheticScene scene = Scene(catalogue, 0.5);
  const SceneView& view = scene.views[0];
  const cv::Mat label = ClassLabelImage(view);
  ASSERT_EQ(label.type(), CV_8UC1);
  int object_pixels = 0;
  for (int y = 0; y < label.rows; ++y) {
    for (int x = 0; x < label.cols; ++x) {
      const int instance = view.instance.at<int32_t>(y, x);
      const int expected = instance < 0 ? 0 : view.objects[static_cast<size_t>(instance)].obj_id;
      ASSERT_EQ(label.at<uint8_t>(y, x), expected) << x << "," << y;
      object_pixels += expected > 0;
    }
  }
  EXPECT_GT(object_pixels, 1000);
}

TEST(YcbWriter, ClassNamesKeepLineNumbersAsIds) {
  const std::vector<std::string> names = ClassNamesById(Catalogue());
  ASSERT_EQ(names.size(), 13u);
  EXPECT_EQ(names[1], "003_cracker_box");
  EXPECT_EQ(names[12], "024_bowl");
  EXPECT_EQ(names[0], "unused_001");
}

TEST(YcbWriter, MvYcbReportsDepthBeyondItsRangeAndNeedsTheSymMovCamCamera) {
  const std::vector<CatalogueObject> catalogue = Catalogue();
  const std::string root = testing_util::TestDir();
  WriteMvYcbDatasetFiles(root, catalogue);
  // Close cameras fit the ~1 m range; far ones lose most of the depth.
  EXPECT_LT(WriteMvYcbSequence(root, 0, Scene(catalogue, 0.5), catalogue), 0.01);
  EXPECT_GT(WriteMvYcbSequence(root, 1, Scene(catalogue, 1.4), catalogue), 0.5);
  // A sequence is never overwritten.
  EXPECT_THROW(WriteMvYcbSequence(root, 0, Scene(catalogue, 0.5), catalogue), core::Error);
  // Another camera is refused, and the refused sequence leaves no folder behind.
  SyntheticScene other = Scene(catalogue, 0.5);
  other.views[2].camera.fx = 600;
  try {
    WriteMvYcbSequence(root, 2, other, catalogue);
    ADD_FAILURE() << "no error";
  } catch (const core::Error& error) {
    EXPECT_NE(std::string(error.what()).find("SymMovCam camera"), std::string::npos)
        << error.what();
  }
  EXPECT_FALSE(fs::exists(MvYcbSequenceDir(root, 2)));
  EXPECT_EQ(RemoveStaleFormatTemporaries(io::DatasetFormat::kMvYcb, root, "train"), 0);
  fs::create_directories(fs::path(root) / "data" / ".sequence000000003.tmp");
  EXPECT_EQ(RemoveStaleFormatTemporaries(io::DatasetFormat::kMvYcb, root, "train"), 1);
  EXPECT_EQ(RemoveStaleFormatTemporaries(io::DatasetFormat::kMvYcb, root, "train"), 0);
}

TEST(YcbWriter, YcbVideoFolderAppearsOnlyWhenComplete) {
  const std::vector<CatalogueObject> catalogue = Catalogue();
  const std::string root = testing_util::TestDir();
  WriteYcbDatasetFiles(root, catalogue);
  const SyntheticScene scene = Scene(catalogue, 0.5);
  WriteYcbVideo(root, 7, scene);
  EXPECT_EQ(YcbVideoItems(root, 7),
            (std::vector<std::string>{"data/0007/000001", "data/0007/000002", "data/0007/000003",
                                      "data/0007/000004"}));
  EXPECT_THROW(WriteYcbVideo(root, 7, scene), core::Error);
  EXPECT_THROW(WriteYcbVideo(root, 10000, scene), core::Error);
  // An interrupted write leaves only a hidden temporary, which the next run removes.
  fs::create_directories(fs::path(root) / "data" / ".0008.tmp");
  EXPECT_TRUE(YcbVideoItems(root, 8).empty());
  EXPECT_EQ(RemoveStaleFormatTemporaries(io::DatasetFormat::kYcbv, root, "train"), 1);
  WriteYcbItemList(root, "train", {7, 8});
  EXPECT_TRUE(fs::is_regular_file(fs::path(root) / "dataset_config" / "train_data_list.txt"));
}

}  // namespace
}  // namespace symfm6d::render
