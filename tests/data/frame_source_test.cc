// One generated scene written in all three layouts (BOP, YCB-Video, MV-YCB SymMovCam) and read
// back through FrameSource and MultiViewDataset: every reader sees the pixels, cameras, poses and
// objects the generator rendered, and the same group gives the same multi-view sample.
#include "symfm6d/data/frame_source.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/random.h"
#include "symfm6d/io/mvycb.h"
#include "symfm6d/io/ycb.h"
#include "symfm6d/mesh/builtin_objects.h"
#include "symfm6d/render/bop_writer.h"
#include "symfm6d/render/generator.h"
#include "symfm6d/render/scene.h"
#include "symfm6d/render/ycb_writer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <string>

#include "tests/testing/error_matchers.h"
#include <unistd.h>

namespace symfm6d::data {
namespace {

namespace fs = std::filesystem;
using io::DatasetFormat;

const std::vector<int> kObjectIds = {2, 13, 19, 21};  // Box, bowl, clamp, foam brick.

class FrameSourceTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new std::string(
        (fs::path(::testing::TempDir()) / ("symfm6d_frame_source_" + std::to_string(::getpid())))
            .string());
    fs::remove_all(*root_);
    mesh::BuiltinOptions mesh_options;
    mesh_options.segments = 16;
    mesh_options.texture_size = 64;
    mesh_options.box_edge = 0.05;
    catalogue_ = new std::vector<render::CatalogueObject>();
    for (const int id : kObjectIds) {
      mesh::BuiltinObject object = mesh::BuiltinObjectById(id, mesh_options);
      catalogue_->push_back(render::MakeCatalogueObject(object.id, object.name,
                                                        std::move(object.mesh), object.symmetry));
    }
    // The SymMovCam camera (MV-YCB requires it), cameras close enough for its ~1 m depth range.
    render::SceneOptions options;
    const geometry::PinholeCamera camera = io::SymMovCamCamera();
    options.width = camera.width;
    options.height = camera.height;
    options.fx = camera.fx, options.fy = camera.fy, options.cx = camera.cx, options.cy = camera.cy;
    options.rig.type = render::RigType::kSymMovCam;
    options.rig.min_distance_m = 0.45;
    options.rig.max_distance_m = 0.6;
    options.placement.objects_min = 4;
    options.placement.objects_max = 4;
    options.placement.area_x = 0.3;
    options.placement.area_y = 0.3;
    options.Check();
    const render::SceneAssets assets = render::MakeSceneAssets(options, 0);
    scene_ = new render::SyntheticScene(
        render::GenerateScene(*catalogue_, assets, options, core::DeriveSeed(3, 0)));
    ASSERT_EQ(scene_->views.size(), 4u);

    render::WriteBopModels(Dir(DatasetFormat::kBop), *catalogue_);
    render::WriteBopScene(Dir(DatasetFormat::kBop), "train", 0, *scene_);
    render::WriteYcbDatasetFiles(Dir(DatasetFormat::kYcbv), *catalogue_);
    render::WriteYcbVideo(Dir(DatasetFormat::kYcbv), 0, *scene_);
    render::WriteYcbItemList(Dir(DatasetFormat::kYcbv), "train", {0});
    render::WriteMvYcbDatasetFiles(Dir(DatasetFormat::kMvYcb), *catalogue_);
    lost_depth_ = render::WriteMvYcbSequence(Dir(DatasetFormat::kMvYcb), 0, *scene_, *catalogue_);
    render::WriteMvYcbSplit(Dir(DatasetFormat::kMvYcb), "train", {0});
  }

  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete scene_;
    delete catalogue_;
    delete root_;
  }

  static std::string Dir(DatasetFormat format) {
    return *root_ + "/" + io::DatasetFormatName(format);
  }

  // Image id of view v in each layout: BOP from 0, YCB-Video from 1, MV-YCB from 50.
  static int ImageId(DatasetFormat format, int v) {
    return format == DatasetFormat::kBop ? v : format == DatasetFormat::kYcbv ? v + 1 : v + 50;
  }

  static DatasetOptions Options(DatasetFormat format) {
    DatasetOptions options;
    options.format = format;
    options.dataset_dir = Dir(format);
    options.split = "train";
    options.num_views = 3;
    options.sample.sampling.points_per_view = 256;
    options.sample.sampling.min_points = 100;
    options.sample.pyramid.num_layers = 2;
    options.sample.fusion.encoder_strides = {4, 8};
    options.sample.fusion.decoder_strides = {4};
    options.seed = 5;
    return options;
  }

  static std::string* root_;
  static std::vector<render::CatalogueObject>* catalogue_;
  static render::SyntheticScene* scene_;
  static double lost_depth_;
};

std::string* FrameSourceTest::root_ = nullptr;
std::vector<render::CatalogueObject>* FrameSourceTest::catalogue_ = nullptr;
render::SyntheticScene* FrameSourceTest::scene_ = nullptr;
double FrameSourceTest::lost_depth_ = 0;

TEST_F(FrameSourceTest, EveryLayoutReadsWhatWasRendered) {
  EXPECT_LT(lost_depth_, 0.01);  // The cameras were placed within MV-YCB's depth range.
  for (const DatasetFormat format :
       {DatasetFormat::kBop, DatasetFormat::kYcbv, DatasetFormat::kMvYcb}) {
    SCOPED_TRACE(io::DatasetFormatName(format));
    const auto source = OpenFrameSource(format, Dir(format), "train");
    EXPECT_EQ(source->format(), format);
    ASSERT_EQ(source->SceneIds(), std::vector<int>{0});
    const std::vector<int> images = source->ImageIds(0, true);
    ASSERT_EQ(images.size(), 4u);
    for (int v = 0; v < 4; ++v) {
      SCOPED_TRACE("view " + std::to_string(v));
      EXPECT_EQ(images[static_cast<size_t>(v)], ImageId(format, v));
      const render::SceneView& truth = scene_->views[static_cast<size_t>(v)];
      const SourceFrame frame = source->ReadFrame(0, ImageId(format, v));
      // Camera and camera pose.
      EXPECT_EQ(frame.camera.width, 640);
      EXPECT_NEAR(frame.camera.fx, truth.camera.fx, 1e-9);
      EXPECT_NEAR(frame.camera.cy, truth.camera.cy, 1e-9);
      ASSERT_TRUE(frame.world_from_cam.has_value());
      EXPECT_TRUE(frame.world_from_cam->ToMatrix4().isApprox(
          truth.annotated_cam_from_world.Inverse().ToMatrix4(), 1e-9));
      // Colour: lossless PNG, or JPEG at quality 95.
      cv::Mat difference;
      cv::absdiff(frame.rgb, truth.rgb, difference);
      const double mean_difference = cv::mean(difference).val[0];
      if (format == DatasetFormat::kMvYcb) {
        EXPECT_LT(mean_difference, 4.0);
      } else {
        EXPECT_EQ(cv::countNonZero(difference.reshape(1)), 0);
      }
      // Depth: within each format's quantisation (0.1 mm; 1/65536 m along the ray).
      int compared = 0;
      for (int y = 0; y < truth.depth.rows; y += 3) {
        for (int x = 0; x < truth.depth.cols; x += 3) {
          const float z = truth.depth.at<float>(y, x), d = frame.depth.at<float>(y, x);
          if (z <= 0 || z > 0.95f) continue;
          ++compared;
          ASSERT_NEAR(d, z, format == DatasetFormat::kMvYcb ? 3e-5 : 6e-5) << x << "," << y;
        }
      }
      EXPECT_GT(compared, 10000);
      // Objects: BOP and MV-YCB annotate every object; YCB-Video those with visible pixels.
      size_t expected_objects = 0;
      for (const render::ObjectView& object : truth.objects) {
        expected_objects += format != DatasetFormat::kYcbv || object.info.px_count_visib > 0;
      }
      ASSERT_EQ(frame.objects.size(), expected_objects);
      size_t k = 0;
      for (const render::ObjectView& object : truth.objects) {
        if (format == DatasetFormat::kYcbv && object.info.px_count_visib == 0) continue;
        const FrameObject& read = frame.objects[k++];
        EXPECT_EQ(read.obj_id, object.obj_id);
        EXPECT_TRUE(read.cam_from_obj.ToMatrix4().isApprox(object.cam_from_obj.ToMatrix4(), 1e-9));
        // The visible mask: BOP's bop19 rule or the class label image; they agree closely.
        const int truth_pixels = cv::countNonZero(object.mask_visib);
        const int read_pixels = cv::countNonZero(read.mask_visib);
        const int both = cv::countNonZero(read.mask_visib & object.mask_visib);
        // Class label images merge the instances of one class: compare single instances.
        const int instances = static_cast<int>(std::count_if(
            truth.objects.begin(), truth.objects.end(),
            [&](const render::ObjectView& other) { return other.obj_id == object.obj_id; }));
        if (truth_pixels > 200 && (format == DatasetFormat::kBop || instances == 1)) {
          EXPECT_GT(static_cast<double>(both) / std::max(truth_pixels, read_pixels), 0.9)
              << "obj_id " << object.obj_id;
        }
        EXPECT_EQ(read.visib_fract >= 0, format == DatasetFormat::kBop);
      }
    }
  }
}

TEST_F(FrameSourceTest, ObjectModelsAgreeAcrossLayouts) {
  const ObjectModels bop = LoadObjectModels(DatasetFormat::kBop, Dir(DatasetFormat::kBop));
  for (const DatasetFormat format : {DatasetFormat::kYcbv, DatasetFormat::kMvYcb}) {
    SCOPED_TRACE(io::DatasetFormatName(format));
    const ObjectModels models = LoadObjectModels(format, Dir(format));
    ASSERT_EQ(models.size(), kObjectIds.size());
    for (const int id : kObjectIds) {
      ASSERT_EQ(models.count(id), 1u) << id;
      const ObjectModel& model = models.at(id);
      const ObjectModel& reference = bop.at(id);
      for (const render::CatalogueObject& object : *catalogue_) {
        if (object.obj_id == id) {
          EXPECT_EQ(model.name, object.name);
        }
      }
      EXPECT_EQ(model.keypoints_in_obj.cols(), 8);
      // The centre from {name}_corners.txt is the mesh's bounding-box centre.
      EXPECT_TRUE(model.centre_in_obj.isApprox(reference.centre_in_obj, 1e-6) ||
                  (model.centre_in_obj - reference.centre_in_obj).norm() < 1e-7);
      EXPECT_EQ(model.hypotheses.size(), reference.hypotheses.size()) << id;
      EXPECT_EQ(model.symmetric(), reference.symmetric()) << id;
      EXPECT_NEAR(model.diameter_m, reference.diameter_m, 1e-6);
      EXPECT_EQ(model.model_points.cols(), 2000);
      // ADD / ADD-S average over every point of points.xyz, as the YCB-Video toolbox does.
      const Eigen::Matrix3Xd all = io::ReadXyzPoints(
          (fs::path(Dir(format)) / "models" / model.name / "points.xyz").string());
      EXPECT_EQ(model.eval_points.cols(), all.cols()) << id;
      EXPECT_GT(model.eval_points.cols(), 2000) << id;
      EXPECT_EQ(model.eval_points_source, "points.xyz, all points");
      // Keypoints lie on the object.
      for (int k = 0; k < 8; ++k) {
        EXPECT_LE((model.keypoints_in_obj.col(k) - model.centre_in_obj).norm(),
                  model.radius_m + 1e-3);
      }
    }
  }
}

TEST_F(FrameSourceTest, SameGroupGivesTheSameSampleInEveryLayout) {
  const ObjectModels bop_models = LoadObjectModels(DatasetFormat::kBop, Dir(DatasetFormat::kBop));
  const MultiViewDataset bop(Options(DatasetFormat::kBop), bop_models);
  const MultiViewDataset ycbv(Options(DatasetFormat::kYcbv),
                              LoadObjectModels(DatasetFormat::kYcbv, Dir(DatasetFormat::kYcbv)));
  const MultiViewDataset mvycb(Options(DatasetFormat::kMvYcb),
                               LoadObjectModels(DatasetFormat::kMvYcb, Dir(DatasetFormat::kMvYcb)));
  // Fixed groups: consecutive images for BOP and YCB-Video, the reference's cyclic groups for
  // MV-YCB (frames 50..52 and their rotations).
  EXPECT_EQ(bop.Groups(0), (std::vector<ViewGroup>{{0, {0, 1, 2}}}));
  EXPECT_EQ(ycbv.Groups(0), (std::vector<ViewGroup>{{0, {1, 2, 3}}}));
  EXPECT_EQ(mvycb.Groups(0),
            (std::vector<ViewGroup>{{0, {50, 51, 52}}, {0, {51, 52, 50}}, {0, {52, 50, 51}}}));
  const std::optional<LoadedSample> a = bop.Get(0, 0);
  const std::optional<LoadedSample> b = ycbv.Get(0, 0);
  const std::optional<LoadedSample> c = mvycb.Get(0, 0);
  ASSERT_TRUE(a && b && c);
  // BOP and YCB-Video hold the same depth (0.1 mm units) and colour: the same points.
  EXPECT_TRUE(a->sample.points.isApprox(b->sample.points, 1e-6));
  // Every layout yields view 0's objects with their poses in view 0's frame.
  for (const LoadedSample* other : {&*b, &*c}) {
    ASSERT_LE(other->objects.size(), a->objects.size());
    for (const preprocess::ObjectTarget& object : other->objects) {
      bool found = false;
      for (const preprocess::ObjectTarget& reference : a->objects) {
        found = found || (reference.class_id == object.class_id &&
                          reference.cam0_from_obj.ToMatrix4().isApprox(
                              object.cam0_from_obj.ToMatrix4(), 1e-9));
      }
      EXPECT_TRUE(found) << "class " << object.class_id;
    }
    for (size_t v = 0; v < 3; ++v) {
      EXPECT_TRUE(
          other->world_from_cams[v].ToMatrix4().isApprox(a->world_from_cams[v].ToMatrix4(), 1e-9));
    }
  }
  // Labels agree on most points (the label images and BOP's visible masks differ at edges).
  int agree = 0, labelled = 0;
  for (size_t i = 0; i < a->sample.targets.labels.size(); ++i) {
    labelled += a->sample.targets.labels[i] > 0;
    agree += a->sample.targets.labels[i] > 0 &&
             a->sample.targets.labels[i] == b->sample.targets.labels[i];
  }
  ASSERT_GT(labelled, 50);
  EXPECT_GT(static_cast<double>(agree) / labelled, 0.9);
  // MV-YCB: offsets point from each object point to the view-0 keypoints of its object (of one
  // of its class's instances: the class label image cannot tell instances apart).
  const preprocess::PointTargets& targets = c->sample.targets;
  int checked = 0;
  for (size_t i = 0; i < targets.labels.size(); ++i) {
    if (targets.labels[i] == 0) continue;
    const Eigen::Vector3f point = c->sample.points.col(static_cast<Eigen::Index>(i));
    const Eigen::Vector3f offset =
        targets.kp_offsets.row(static_cast<Eigen::Index>(i)).segment<3>(0).transpose();
    float best = std::numeric_limits<float>::infinity();
    for (const preprocess::ObjectTarget& object : c->objects) {
      if (object.class_id != targets.labels[i]) continue;
      const Eigen::Vector3d keypoint =
          object.cam0_from_obj * Eigen::Vector3d(object.keypoints_in_obj.col(0));
      best = std::min(best, (point - offset - keypoint.cast<float>()).norm());
    }
    EXPECT_LT(best, 1e-5f);
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

TEST_F(FrameSourceTest, YcbListsGroupRealVideosAndKeepSyntheticFramesSingle) {
  const std::string list = *root_ + "/mixed_list.txt";
  {
    std::ofstream out(list);
    out << "data/0000/000001\ndata/0000/000002\ndata_syn/000007\ndata_syn/000009\n";
  }
  const auto source = OpenFrameSource(DatasetFormat::kYcbv, Dir(DatasetFormat::kYcbv), list);
  EXPECT_EQ(source->SceneIds(), (std::vector<int>{kYcbSyntheticScene, 0}));
  EXPECT_TRUE(source->ImageIds(kYcbSyntheticScene, true).empty());
  EXPECT_EQ(source->ImageIds(kYcbSyntheticScene, false), (std::vector<int>{7, 9}));
  EXPECT_EQ(source->ImageIds(0, true), (std::vector<int>{1, 2}));
  // A missing data_syn frame is an error naming its files.
  EXPECT_ERROR_NAMING(source->ReadFrame(kYcbSyntheticScene, 7), "data_syn/000007-meta.mat");
}

TEST_F(FrameSourceTest, BadInputNamesTheFile) {
  // A split without a list.
  EXPECT_ERROR_NAMING(OpenFrameSource(DatasetFormat::kYcbv, Dir(DatasetFormat::kYcbv), "test"),
                      "dataset_config/test_data_list.txt");
  EXPECT_ERROR_NAMING(OpenFrameSource(DatasetFormat::kMvYcb, Dir(DatasetFormat::kMvYcb), "val"),
                      "image_sets/val.txt");
  // A class in the annotations without a model: the frame's files are named.
  ObjectModels models = LoadObjectModels(DatasetFormat::kYcbv, Dir(DatasetFormat::kYcbv));
  for (const render::ObjectView& object : scene_->views[0].objects) {
    if (object.info.px_count_visib > 0) {
      models.erase(object.obj_id);
      break;
    }
  }
  ASSERT_FALSE(models.empty());
  const MultiViewDataset dataset(Options(DatasetFormat::kYcbv), models);
  EXPECT_ERROR_NAMING(dataset.Get(0, 0), "data/0000/000001");
  // No class with points.
  const std::string empty = *root_ + "/no_models";
  fs::create_directories(empty + "/dataset_config");
  std::ofstream(empty + "/dataset_config/classes.txt") << "002_master_chef_can\n";
  EXPECT_ERROR_NAMING(LoadObjectModels(DatasetFormat::kYcbv, empty), "points.xyz");
  EXPECT_ERROR_NAMING(LoadObjectModels(DatasetFormat::kMvYcb, empty), "classes_with_numbers.txt");
}

}  // namespace
}  // namespace symfm6d::data
