#include "symfm6d/data/dataset.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/random.h"
#include "symfm6d/data/loader.h"
#include "symfm6d/eval/pose_error.h"
#include "symfm6d/io/bop.h"
#include "symfm6d/mesh/builtin_objects.h"
#include "symfm6d/mesh/keypoints.h"
#include "symfm6d/mesh/mesh_io.h"
#include "symfm6d/render/bop_writer.h"
#include "symfm6d/render/generator.h"
#include "symfm6d/render/scene.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <string>

#include "tests/testing/error_matchers.h"
#include <unistd.h>

namespace symfm6d::data {
namespace {

namespace fs = std::filesystem;

constexpr int kScenes = 2;
constexpr int kViewsPerScene = 8;  // SymMovCam (4 cameras) × 2 view sets.
const std::vector<int> kObjectIds = {2, 13, 19, 21};

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc);
  out << text;
}

class DatasetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new std::string(
        (fs::path(::testing::TempDir()) / ("symfm6d_dataset_test_" + std::to_string(::getpid())))
            .string());
    fs::remove_all(*root_);
    dataset_ = new std::string(*root_ + "/ds");
    fs::create_directories(*dataset_);
    mesh::BuiltinOptions mesh_options;
    mesh_options.segments = 16;
    mesh_options.texture_size = 64;
    mesh_options.box_edge = 0.05;
    std::vector<render::CatalogueObject> catalogue;
    for (const int id : kObjectIds) {
      mesh::BuiltinObject object = mesh::BuiltinObjectById(id, mesh_options);
      catalogue.push_back(render::MakeCatalogueObject(object.id, object.name,
                                                      std::move(object.mesh), object.symmetry));
    }
    render::SceneOptions options;
    options.width = 160;
    options.height = 120;
    options.rig.type = render::RigType::kSymMovCam;
    options.view_sets = 2;
    options.placement.objects_min = 3;
    options.placement.objects_max = 4;
    options.placement.area_x = 0.4;
    options.placement.area_y = 0.4;
    options.Check();
    const render::SceneAssets assets = render::MakeSceneAssets(options, 0);
    render::WriteBopModels(*dataset_, catalogue);
    for (int scene_id = 0; scene_id < kScenes; ++scene_id) {
      const render::SyntheticScene scene =
          render::GenerateScene(catalogue, assets, options, core::DeriveSeed(11, scene_id));
      render::WriteBopScene(*dataset_, "train", scene_id, scene);
    }
    ObjectModelOptions model_options;
    model_options.num_model_points = 500;
    models_ = new ObjectModels(LoadBopObjectModels(*dataset_, model_options));
  }

  static void TearDownTestSuite() {
    fs::remove_all(*root_);
    delete models_;
    delete dataset_;
    delete root_;
  }

  // Small, consistent sample options: 256 points per view, a 2-layer pyramid.
  static DatasetOptions Options(int num_views = 3) {
    DatasetOptions options;
    options.dataset_dir = *dataset_;
    options.split = "train";
    options.num_views = num_views;
    options.sample.sampling.points_per_view = 256;
    options.sample.sampling.min_points = 100;
    options.sample.pyramid.num_layers = 2;
    options.sample.fusion.encoder_strides = {4, 8};
    options.sample.fusion.decoder_strides = {4};
    options.seed = 5;
    return options;
  }

  // A copy of the dataset another test may damage.
  static std::string CopyDataset(const std::string& name) {
    const std::string copy = *root_ + "/" + name;
    fs::remove_all(copy);
    fs::copy(*dataset_, copy, fs::copy_options::recursive);
    return copy;
  }

  static std::string* root_;
  static std::string* dataset_;
  static ObjectModels* models_;
};

std::string* DatasetTest::root_ = nullptr;
std::string* DatasetTest::dataset_ = nullptr;
ObjectModels* DatasetTest::models_ = nullptr;

TEST_F(DatasetTest, LoadsObjectModels) {
  ASSERT_EQ(models_->size(), kObjectIds.size());
  for (const int id : kObjectIds) {
    ASSERT_EQ(models_->count(id), 1u) << id;
    const ObjectModel& model = models_->at(id);
    EXPECT_EQ(model.class_id, id);
    EXPECT_EQ(model.name, mesh::BuiltinObjectById(id).name);  // From models_names.json.
    EXPECT_EQ(model.keypoints_in_obj.cols(), 8);
    EXPECT_EQ(model.model_points.cols(), 500);
    EXPECT_GT(model.diameter_m, 0.01);
    EXPECT_LT(model.diameter_m, 0.5);  // Metres, not millimetres.
    EXPECT_GT(model.radius_m, 0.4 * model.diameter_m);
    EXPECT_LE(model.radius_m, 0.5 * model.diameter_m * 1.5);
    ASSERT_FALSE(model.hypotheses.empty());
    EXPECT_TRUE(model.hypotheses[0].ToMatrix4().isIdentity(1e-12));
    // Keypoints lie within the model's extent around the centre.
    for (int k = 0; k < 8; ++k) {
      EXPECT_LE((model.keypoints_in_obj.col(k) - model.centre_in_obj).norm(),
                model.radius_m + 1e-6);
    }
  }
  EXPECT_FALSE(models_->at(2).symmetric());
  EXPECT_EQ(models_->at(2).hypotheses.size(), 1u);
  EXPECT_TRUE(models_->at(13).symmetric());
  EXPECT_EQ(models_->at(13).hypotheses.size(), 16u);  // Continuous, 16 steps.
  EXPECT_EQ(models_->at(19).hypotheses.size(), 2u);
  EXPECT_GT(models_->at(21).hypotheses.size(), 1u);
  // Deterministic.
  ObjectModelOptions model_options;
  model_options.num_model_points = 500;
  const ObjectModels again = LoadBopObjectModels(*dataset_, model_options);
  EXPECT_TRUE(again.at(19).keypoints_in_obj.isApprox(models_->at(19).keypoints_in_obj));
}

TEST_F(DatasetTest, ObjectsWithoutNamesAreNamedByTheirFiles) {
  const std::string copy = CopyDataset("names");
  fs::remove(copy + "/models/models_names.json");
  EXPECT_EQ(LoadBopObjectModels(copy).at(13).name, "obj_000013");
  WriteText(copy + "/models/models_names.json", "[\"bowl\"]");
  EXPECT_ERROR_NAMING(LoadBopObjectModels(copy), "models_names.json");
}

TEST_F(DatasetTest, KeypointFilesOverrideFps) {
  const std::string copy = CopyDataset("kps");
  fs::create_directories(copy + "/models/kps");
  std::string lines;
  for (int k = 0; k < 8; ++k) lines += std::to_string(0.001 * k) + " 0.01 -0.02\n";
  WriteText(copy + "/models/kps/obj_000002_8_kps.txt", lines);
  const ObjectModels models = LoadBopObjectModels(copy);
  EXPECT_NEAR(models.at(2).keypoints_in_obj(0, 7), 0.007, 1e-9);
  EXPECT_NEAR(models.at(2).keypoints_in_obj(2, 3), -0.02, 1e-9);
  WriteText(copy + "/models/kps/obj_000002_8_kps.txt", "0 0 0\n");
  EXPECT_ERROR_NAMING(LoadBopObjectModels(copy), "obj_000002_8_kps.txt");
}

TEST_F(DatasetTest, AddAveragesOverTheToolboxPointSets) {
  // The generator writes models_eval/, and the default point set is its vertices.
  for (const int id : kObjectIds) {
    const ObjectModel& model = models_->at(id);
    const mesh::Mesh eval_mesh =
        mesh::ReadBopPly(*dataset_ + "/models_eval/obj_" + io::BopId(id) + ".ply");
    EXPECT_EQ(model.eval_points_source, "models_eval vertices");
    ASSERT_EQ(model.eval_points.cols(), eval_mesh.num_vertices()) << id;
    EXPECT_TRUE(model.eval_points.isApprox(eval_mesh.vertices)) << id;
    EXPECT_GT(model.eval_points.cols(), model.model_points.cols()) << id;
  }

  // Object 2 becomes a mesh whose vertices crowd one corner: 2 triangles spanning the square
  // [0, 0.1]² (z = 0), and a fan of 40 tiny triangles near the corner (0, 0).
  const std::string copy = CopyDataset("eval_points");
  fs::remove_all(copy + "/models_eval");
  mesh::Mesh square;
  std::vector<Eigen::Vector3d> v = {{0, 0, 0}, {0.1, 0, 0}, {0.1, 0.1, 0}, {0, 0.1, 0}};
  std::vector<Eigen::Vector3i> f = {{0, 1, 2}, {0, 2, 3}};
  for (int i = 0; i < 40; ++i) {
    const double a = 0.5 * M_PI * i / 40, b = 0.5 * M_PI * (i + 1) / 40;
    v.push_back({0.002 * std::cos(a), 0.002 * std::sin(a), 0});
    v.push_back({0.002 * std::cos(b), 0.002 * std::sin(b), 0});
    const int n = static_cast<int>(v.size());
    f.push_back({0, n - 2, n - 1});
  }
  square.vertices.resize(3, static_cast<Eigen::Index>(v.size()));
  for (size_t i = 0; i < v.size(); ++i) square.vertices.col(static_cast<Eigen::Index>(i)) = v[i];
  square.faces.resize(3, static_cast<Eigen::Index>(f.size()));
  for (size_t i = 0; i < f.size(); ++i) square.faces.col(static_cast<Eigen::Index>(i)) = f[i];
  mesh::WriteBopPly(square, copy + "/models/obj_000002.ply");
  const ObjectModels toolbox = LoadBopObjectModels(copy);
  ObjectModelOptions sampled_options;
  sampled_options.eval_points = EvalPoints::kSamples;
  const ObjectModels sampled = LoadBopObjectModels(copy, sampled_options);
  const ObjectModel& vertices = toolbox.at(2);
  EXPECT_EQ(vertices.eval_points_source, "model vertices");
  EXPECT_EQ(sampled.at(2).eval_points_source, "surface samples");
  EXPECT_EQ(sampled.at(2).eval_points.cols(), 2000);

  // A quarter turn about z: each point moves by sqrt(2) times its distance from the axis. Over
  // the vertices (by hand): the square's corners give sqrt(2) * (0 + 0.1 + 0.1 sqrt(2) + 0.1),
  // the fan's points (written once per triangle, merged on reading) 0.002 sqrt(2) each.
  const geometry::Rigid3d gt;
  const geometry::Rigid3d est(Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitZ()).matrix(),
                              Eigen::Vector3d::Zero());
  const int points = static_cast<int>(vertices.eval_points.cols());
  ASSERT_EQ(points, 4 + 41);
  const double by_hand = std::sqrt(2.0) * (0.1 + 0.1 * std::sqrt(2.0) + 0.1 + 41 * 0.002) / points;
  EXPECT_NEAR(eval::Add(vertices.eval_points, est, gt), by_hand, 1e-7);
  // Surface samples spread over the square: their mean distance from the axis is about 0.0765
  // (the mean of |p| over the square), far from the vertices' 0.0106.
  const double over_samples = eval::Add(sampled.at(2).eval_points, est, gt);
  EXPECT_NEAR(over_samples, std::sqrt(2.0) * 0.0765, 0.005);
  EXPECT_GT(over_samples, 5 * by_hand);

  // ADD-S of a 5 cm shift within the plane: over the vertices most shifted points are about 5 cm
  // from every vertex (brute force below), over samples that cover the square half of them land
  // on it (about 1.25 cm).
  const geometry::Rigid3d shifted(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.05, 0, 0));
  double brute_force = 0;
  for (Eigen::Index i = 0; i < vertices.eval_points.cols(); ++i) {
    double nearest = std::numeric_limits<double>::infinity();
    for (Eigen::Index j = 0; j < vertices.eval_points.cols(); ++j) {
      nearest = std::min(nearest, (vertices.eval_points.col(i) -
                                   (vertices.eval_points.col(j) + shifted.translation()))
                                      .norm());
    }
    brute_force += nearest / static_cast<double>(vertices.eval_points.cols());
  }
  const double adds_vertices = eval::AddS(vertices.eval_points, shifted, gt);
  EXPECT_NEAR(adds_vertices, brute_force, 1e-12);
  const double adds_samples = eval::AddS(sampled.at(2).eval_points, shifted, gt);
  EXPECT_NEAR(adds_samples, 0.0125, 0.003);
  EXPECT_GT(adds_vertices, 3 * adds_samples);

  // models_eval/ wins over the model's own vertices.
  fs::create_directories(copy + "/models_eval");
  // Resampled with 5 mm edges, the vertices spread over the square as the samples do (the
  // fan's 41 points are then a few per cent of them).
  mesh::WriteBopPly(mesh::SubdivideLongEdges(square, 0.005), copy + "/models_eval/obj_000002.ply");
  const ObjectModel resampled = LoadBopObjectModels(copy).at(2);
  EXPECT_EQ(resampled.eval_points_source, "models_eval vertices");
  EXPECT_GT(resampled.eval_points.cols(), 500);
  EXPECT_NEAR(eval::Add(resampled.eval_points, est, gt), over_samples, 0.1 * over_samples);
}

TEST_F(DatasetTest, FixedGroupsAreConsecutive) {
  const MultiViewDataset dataset(Options(3), *models_);
  // 8 images per scene: groups {0,1,2}, {3,4,5}; images 6, 7 are left over.
  ASSERT_EQ(dataset.size(), kScenes * 2);
  const std::vector<ViewGroup> groups = dataset.Groups(0);
  ASSERT_EQ(groups.size(), 4u);
  EXPECT_EQ(groups[0], (ViewGroup{0, {0, 1, 2}}));
  EXPECT_EQ(groups[1], (ViewGroup{0, {3, 4, 5}}));
  EXPECT_EQ(groups[2], (ViewGroup{1, {0, 1, 2}}));
  EXPECT_EQ(groups[3], (ViewGroup{1, {3, 4, 5}}));
  EXPECT_EQ(dataset.Groups(7), groups);  // Fixed: the same every epoch.

  DatasetOptions single = Options(1);
  single.max_scenes = 1;
  const MultiViewDataset single_view(single, *models_);
  EXPECT_EQ(single_view.size(), kViewsPerScene);
  EXPECT_EQ(single_view.Groups(0)[5], (ViewGroup{0, {5}}));

  DatasetOptions only_one = Options(3);
  only_one.scene_ids = {1};
  EXPECT_EQ(MultiViewDataset(only_one, *models_).Groups(0)[0], (ViewGroup{1, {0, 1, 2}}));
}

TEST_F(DatasetTest, RandomGroupsArePermutationsPerSceneAndEpoch) {
  DatasetOptions options = Options(4);
  options.random_grouping = true;
  const MultiViewDataset dataset(options, *models_);
  ASSERT_EQ(dataset.size(), kScenes * 2);
  std::vector<std::vector<ViewGroup>> epochs;
  for (int epoch = 0; epoch < 4; ++epoch) {
    const std::vector<ViewGroup> groups = dataset.Groups(epoch);
    ASSERT_EQ(static_cast<int64_t>(groups.size()), dataset.size());
    for (int scene = 0; scene < kScenes; ++scene) {
      std::vector<int> ids;
      for (const ViewGroup& group : groups) {
        if (group.scene_id != scene) continue;
        EXPECT_EQ(group.image_ids.size(), 4u);
        ids.insert(ids.end(), group.image_ids.begin(), group.image_ids.end());
      }
      std::sort(ids.begin(), ids.end());
      EXPECT_EQ(ids, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7})) << "epoch " << epoch;
    }
    EXPECT_EQ(dataset.Groups(epoch), groups);  // Same epoch, same groups.
    for (int64_t i = 0; i < dataset.size(); ++i) {
      EXPECT_EQ(dataset.Group(epoch, i), groups[static_cast<size_t>(i)]);
    }
    epochs.push_back(groups);
  }
  EXPECT_TRUE(epochs[0] != epochs[1] || epochs[1] != epochs[2] || epochs[2] != epochs[3]);
  EXPECT_NE(epochs[0], epochs[1]);
  // Another seed, other groups.
  options.seed = 99;
  EXPECT_NE(MultiViewDataset(options, *models_).Groups(0), epochs[0]);
}

TEST_F(DatasetTest, GetIsDeterministic) {
  DatasetOptions options = Options(3);
  options.random_grouping = true;
  options.augment = true;
  const MultiViewDataset dataset(options, *models_);
  const std::optional<LoadedSample> a = dataset.Get(2, 1);
  const std::optional<LoadedSample> b = dataset.Get(2, 1);
  const std::optional<LoadedSample> c = dataset.Get(3, 1);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->group, b->group);
  EXPECT_EQ(a->group, dataset.Groups(2)[1]);
  EXPECT_TRUE(a->sample.points == b->sample.points);
  EXPECT_TRUE(a->sample.features == b->sample.features);
  EXPECT_EQ(a->sample.targets.labels, b->sample.targets.labels);
  EXPECT_EQ(a->sample.choose, b->sample.choose);
  EXPECT_FALSE(a->sample.features == c->sample.features);
  EXPECT_THROW(dataset.Get(0, dataset.size()), core::Error);
}

TEST_F(DatasetTest, SampleTargetsMatchTheGroundTruth) {
  DatasetOptions options = Options(3);
  const MultiViewDataset dataset(options, *models_);
  const io::BopScene scene = io::BopDataset(*dataset_, "train").ReadScene(0);
  int foreground_total = 0;
  for (int64_t index = 0; index < dataset.size(); ++index) {
    const std::optional<LoadedSample> loaded = dataset.Get(0, index);
    ASSERT_TRUE(loaded.has_value());
    const preprocess::Sample& sample = loaded->sample;
    ASSERT_EQ(sample.num_views, 3);
    ASSERT_EQ(sample.points_per_view, 256);
    ASSERT_EQ(sample.points.cols(), 3 * 256);
    ASSERT_EQ(sample.choose.size(), 3u);
    for (const auto& choose : sample.choose) EXPECT_EQ(choose.size(), 256u);
    ASSERT_EQ(loaded->world_from_cams.size(), 3u);
    ASSERT_EQ(loaded->cameras.size(), 3u);
    EXPECT_EQ(loaded->cameras[0].width, 160);

    // Objects: view 0's annotations, in scene_gt order.
    const io::BopScene& s = index < 2 ? scene : io::BopDataset(*dataset_, "train").ReadScene(1);
    const io::BopImage& image0 = s.image(loaded->group.image_ids[0]);
    ASSERT_EQ(loaded->objects.size(), image0.gt.size());
    std::set<int> classes = {0};
    for (size_t j = 0; j < loaded->objects.size(); ++j) {
      EXPECT_EQ(loaded->objects[j].class_id, image0.gt[j].obj_id);
      EXPECT_TRUE(loaded->objects[j].cam0_from_obj.ToMatrix4().isApprox(
          image0.gt[j].cam_from_obj.ToMatrix4()));
      classes.insert(loaded->objects[j].class_id);
    }
    EXPECT_TRUE(
        loaded->world_from_cams[0].ToMatrix4().isApprox(image0.world_from_cam->ToMatrix4()));

    const preprocess::PointTargets& targets = sample.targets;
    ASSERT_EQ(targets.labels.size(), 3u * 256u);
    for (Eigen::Index i = 0; i < sample.points.cols(); ++i) {
      const int label = targets.labels[static_cast<size_t>(i)];
      ASSERT_EQ(classes.count(label), 1u) << "label " << label;
      if (label == 0) {
        EXPECT_EQ(targets.kp_offsets.row(i).norm(), 0.f);
        continue;
      }
      ++foreground_total;
      // One instance per class here: the object of the point.
      const auto object =
          std::find_if(loaded->objects.begin(), loaded->objects.end(),
                       [&](const preprocess::ObjectTarget& o) { return o.class_id == label; });
      const Eigen::Vector3d point = sample.points.col(i).cast<double>();
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d offset =
            targets.kp_offsets.block<1, 3>(i, 3 * k).transpose().cast<double>();
        const Eigen::Vector3d keypoint =
            object->cam0_from_obj * Eigen::Vector3d(object->keypoints_in_obj.col(k));
        ASSERT_LT((point - offset - keypoint).norm(), 1e-4);
      }
      const Eigen::Vector3d centre = object->cam0_from_obj * object->centre_in_obj;
      const Eigen::Vector3d ctr_offset = targets.ctr_offsets.row(i).transpose().cast<double>();
      ASSERT_LT((point - ctr_offset - centre).norm(), 1e-4);
    }
  }
  EXPECT_GT(foreground_total, 50);
}

// The points of views 1 and 2, fused into view 0's frame, land on the object they are labelled
// with: in that object's frame (cam0_from_obj⁻¹) they lie inside its bounding box. This holds only
// when the views' object labels index view 0's objects and the camera poses are right.
TEST_F(DatasetTest, OtherViewsLandOnTheirObjectsInView0sFrame) {
  DatasetOptions options = Options(3);
  options.sample.fill_depth = false;  // Exact depths (ip_basic smooths object borders).
  const MultiViewDataset dataset(options, *models_);
  int checked = 0;
  std::map<int, int> per_view;
  for (int64_t index = 0; index < dataset.size(); ++index) {
    const std::optional<LoadedSample> loaded = dataset.Get(0, index);
    ASSERT_TRUE(loaded.has_value());
    const preprocess::Sample& sample = loaded->sample;
    std::map<int, Eigen::Vector3d> centre_from_view0;
    for (Eigen::Index i = 0; i < sample.points.cols(); ++i) {
      const int label = sample.targets.labels[static_cast<size_t>(i)];
      if (label == 0) continue;
      const int view = static_cast<int>(i / sample.points_per_view);
      const preprocess::ObjectTarget& object =
          *std::find_if(loaded->objects.begin(), loaded->objects.end(),
                        [&](const preprocess::ObjectTarget& o) { return o.class_id == label; });
      const ObjectModel& model = models_->at(label);
      const Eigen::Vector3d point = sample.points.col(i).cast<double>();
      const Eigen::Vector3d in_obj = object.cam0_from_obj.Inverse() * point;
      const Eigen::Vector3d lo = model.model_points.rowwise().minCoeff();
      const Eigen::Vector3d hi = model.model_points.rowwise().maxCoeff();
      const double tolerance = 0.008;  // Visibility delta 5 mm, depth rounding, sampling.
      EXPECT_TRUE((in_obj.array() >= lo.array() - tolerance).all() &&
                  (in_obj.array() <= hi.array() + tolerance).all())
          << "view " << view << " label " << label << " point in object frame "
          << in_obj.transpose();
      // The centre recovered from the point's offset is the same in every view.
      const Eigen::Vector3d centre =
          point - sample.targets.ctr_offsets.row(i).transpose().cast<double>();
      if (view == 0) {
        centre_from_view0.emplace(label, centre);
      } else if (centre_from_view0.count(label)) {
        EXPECT_LT((centre - centre_from_view0.at(label)).norm(), 1e-4);
      }
      ++per_view[view];
      ++checked;
    }
  }
  EXPECT_GT(per_view[1], 10);
  EXPECT_GT(per_view[2], 10);
  EXPECT_GT(checked, 50);
}

// Real BOP data need not list the objects of every view in the same order: the labels of the
// other views follow the objects (matched by obj_id), not the positions in scene_gt.json.
TEST_F(DatasetTest, MatchesObjectsAcrossViewsWhoseGtOrderDiffers) {
  const std::string copy = CopyDataset("reordered");
  const std::string scene_dir = copy + "/train/000000";
  const std::string im = "1";  // View 1 of group {0, 1, 2}.
  nlohmann::json gt = nlohmann::json::parse(ReadText(scene_dir + "/scene_gt.json"));
  nlohmann::json info = nlohmann::json::parse(ReadText(scene_dir + "/scene_gt_info.json"));
  const int n = static_cast<int>(gt[im].size());
  ASSERT_GE(n, 3);
  std::reverse(gt[im].begin(), gt[im].end());
  std::reverse(info[im].begin(), info[im].end());
  WriteText(scene_dir + "/scene_gt.json", gt.dump());
  WriteText(scene_dir + "/scene_gt_info.json", info.dump());
  for (const std::string folder : {"mask", "mask_visib"}) {
    auto mask = [&](int k, const std::string& suffix) {
      return scene_dir + "/" + folder + "/000001_" + io::BopId(k) + ".png" + suffix;
    };
    for (int k = 0; k < n; ++k) fs::rename(mask(k, ""), mask(n - 1 - k, ".tmp"));
    for (int k = 0; k < n; ++k) fs::rename(mask(k, ".tmp"), mask(k, ""));
  }
  DatasetOptions options = Options(3);
  options.sample.fill_depth = false;
  const MultiViewDataset original(options, *models_);
  options.dataset_dir = copy;
  const MultiViewDataset reordered(options, *models_);
  const std::optional<LoadedSample> a = original.Get(0, 0);
  const std::optional<LoadedSample> b = reordered.Get(0, 0);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->group, (ViewGroup{0, {0, 1, 2}}));
  EXPECT_TRUE(a->sample.points == b->sample.points);
  EXPECT_EQ(a->sample.targets.labels, b->sample.targets.labels);
  EXPECT_TRUE(a->sample.targets.kp_offsets == b->sample.targets.kp_offsets);
  int view1_foreground = 0;
  for (int i = 256; i < 512; ++i) view1_foreground += a->sample.targets.labels[i] > 0;
  EXPECT_GT(view1_foreground, 5);
}

TEST_F(DatasetTest, CameraNoisePerturbsViewsAfterTheFirst) {
  const MultiViewDataset clean(Options(3), *models_);
  DatasetOptions options = Options(3);
  options.camera_noise.rotation_deg = 2.0;
  options.camera_noise.translation_m = 0.01;
  const MultiViewDataset noisy(options, *models_);
  const std::optional<LoadedSample> a = clean.Get(0, 0);
  const std::optional<LoadedSample> b = noisy.Get(0, 0);
  ASSERT_TRUE(a && b);
  EXPECT_TRUE(a->world_from_cams[0].ToMatrix4() == b->world_from_cams[0].ToMatrix4());
  for (int v = 1; v < 3; ++v) {
    const geometry::Rigid3d& p = a->world_from_cams[static_cast<size_t>(v)];
    const geometry::Rigid3d& q = b->world_from_cams[static_cast<size_t>(v)];
    const double angle = geometry::RotationAngleDegrees(p.rotation(), q.rotation());
    const double shift = (p.translation() - q.translation()).norm();
    EXPECT_GT(angle + 100 * shift, 1e-3) << "view " << v;
    EXPECT_LT(angle, 10.0);
    EXPECT_LT(shift, 0.1);
  }
  // The ground truth stays view 0's.
  ASSERT_EQ(a->objects.size(), b->objects.size());
  for (size_t j = 0; j < a->objects.size(); ++j) {
    EXPECT_TRUE(a->objects[j].cam0_from_obj.ToMatrix4() == b->objects[j].cam0_from_obj.ToMatrix4());
  }
  EXPECT_TRUE(noisy.Get(0, 0)->world_from_cams[1].ToMatrix4() == b->world_from_cams[1].ToMatrix4());
}

TEST_F(DatasetTest, MinVisibFractDropsObjects) {
  DatasetOptions options = Options(1);
  options.min_visib_fract = 1.0;  // Only fully visible objects (none of the clutter, usually).
  const MultiViewDataset strict(options, *models_);
  const MultiViewDataset lenient(Options(1), *models_);
  size_t strict_objects = 0, lenient_objects = 0;
  for (int64_t index = 0; index < 4; ++index) {
    strict_objects += strict.Get(0, index)->objects.size();
    lenient_objects += lenient.Get(0, index)->objects.size();
  }
  EXPECT_LT(strict_objects, lenient_objects);
}

TEST_F(DatasetTest, GroupsFileRoundTrips) {
  const std::vector<ViewGroup> groups = {{1, {4, 2, 7}}, {0, {0, 5, 6}}};
  const std::string path = *root_ + "/groups.json";
  WriteViewGroups(path, groups);
  EXPECT_EQ(ReadViewGroups(path), groups);
  DatasetOptions options = Options(3);
  options.groups_file = path;
  const MultiViewDataset dataset(options, *models_);
  EXPECT_EQ(dataset.size(), 2);
  EXPECT_EQ(dataset.Groups(0), groups);
  EXPECT_EQ(dataset.Get(0, 0)->group, groups[0]);
  // One view from the same file: view 0 of every group, so both see the same first images.
  DatasetOptions single = Options(1);
  single.groups_file = path;
  const MultiViewDataset one_view(single, *models_);
  EXPECT_EQ(one_view.Groups(0), (std::vector<ViewGroup>{{1, {4}}, {0, {0}}}));
  // Fewer images than views cannot be filled.
  WriteViewGroups(path, {{1, {4, 2}}});
  EXPECT_ERROR_NAMING(MultiViewDataset(options, *models_),
                      "2 images, DatasetOptions.num_views is 3");

  WriteText(path, R"([{"scene_id": 0, "image_ids": [0, "x"]}])");
  EXPECT_ERROR_NAMING(ReadViewGroups(path), "groups.json");
  WriteText(path, R"([{"scene_id": 0, "image_ids": [0, 1, 99]}])");
  EXPECT_ERROR_NAMING(MultiViewDataset(options, *models_), "groups.json");
  WriteText(path, "[{");
  EXPECT_ERROR_NAMING(ReadViewGroups(path), "groups.json");
  EXPECT_ERROR_NAMING(ReadViewGroups(*root_ + "/missing.json"), "missing.json");
}

TEST_F(DatasetTest, MissingDatasetIsAnError) {
  DatasetOptions options = Options(3);
  options.dataset_dir = *root_ + "/no_such_dataset";
  EXPECT_ERROR_NAMING(MultiViewDataset(options, *models_), "no_such_dataset");
  EXPECT_ERROR_NAMING(LoadBopObjectModels(options.dataset_dir), "models_info.json");
  options.dataset_dir = *dataset_;
  options.split = "test";
  EXPECT_ERROR_NAMING(MultiViewDataset(options, *models_), "test");
}

TEST_F(DatasetTest, UnknownObjectIdIsAnError) {
  const std::string copy = CopyDataset("unknown_obj");
  const std::string gt_path = copy + "/train/000001/scene_gt.json";
  nlohmann::json gt = nlohmann::json::parse(ReadText(gt_path));
  gt["3"][0]["obj_id"] = 99;
  WriteText(gt_path, gt.dump());
  DatasetOptions options = Options(3);
  options.dataset_dir = copy;
  EXPECT_ERROR_NAMING(MultiViewDataset(options, *models_), "000001/scene_gt.json");
}

TEST_F(DatasetTest, CorruptDepthIsAnErrorNamingTheFile) {
  const std::string copy = CopyDataset("bad_depth");
  const std::string depth_path = copy + "/train/000000/depth/000001.png";
  const std::string bytes = ReadText(depth_path);
  WriteText(depth_path, bytes.substr(0, bytes.size() / 3));
  DatasetOptions options = Options(3);
  options.dataset_dir = copy;
  const MultiViewDataset dataset(options, *models_);
  EXPECT_ERROR_NAMING(dataset.Get(0, 0), "depth/000001.png");
  EXPECT_TRUE(dataset.Get(0, 1).has_value());  // Other groups still load.
}

TEST(DatasetOptions, CheckNamesTheOption) {
  DatasetOptions options;
  options.dataset_dir = "x";
  EXPECT_NO_THROW(options.Check());
  options.num_views = 0;
  EXPECT_ERROR_NAMING(options.Check(), "num_views");
  options.num_views = 3;
  options.min_visib_fract = 1.5;
  EXPECT_ERROR_NAMING(options.Check(), "min_visib_fract");
  options.min_visib_fract = 0;
  options.max_scenes = 0;
  EXPECT_ERROR_NAMING(options.Check(), "max_scenes");
  options.max_scenes = -1;
  options.camera_noise.rotation_deg = -1;
  EXPECT_ERROR_NAMING(options.Check(), "rotation_deg");
  options.camera_noise.rotation_deg = 0;
  options.augmentation.saturation = -1;
  EXPECT_ERROR_NAMING(options.Check(), "saturation");
  options.augmentation.saturation = 0.2;
  options.dataset_dir.clear();
  EXPECT_ERROR_NAMING(options.Check(), "dataset_dir");

  CameraNoiseOptions noise;
  EXPECT_FALSE(noise.enabled());
  noise.translation_m = -0.1;
  EXPECT_ERROR_NAMING(noise.Check(), "translation_m");

  ObjectModelOptions model;
  EXPECT_NO_THROW(model.Check());
  model.num_keypoints = 0;
  EXPECT_ERROR_NAMING(model.Check(), "num_keypoints");
  model.num_keypoints = 8;
  model.continuous_steps = 0;
  EXPECT_ERROR_NAMING(model.Check(), "continuous_steps");
}

// The loader: full-size pyramids (4 layers need 3 x 512 points for knn = 16 in the last one).
DatasetOptions LoaderOptionsFor(const std::string& dir) {
  DatasetOptions options;
  options.dataset_dir = dir;
  options.num_views = 3;
  options.sample.sampling.points_per_view = 512;
  options.sample.sampling.min_points = 100;
  options.seed = 5;
  return options;
}

TEST(EpochOrder, IsAPermutationSeededByEpoch) {
  const std::vector<int64_t> a = EpochOrder(20, 0, 1, true), b = EpochOrder(20, 0, 1, true);
  const std::vector<int64_t> c = EpochOrder(20, 1, 1, true);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  std::vector<int64_t> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  for (int64_t i = 0; i < 20; ++i) EXPECT_EQ(sorted[i], i);
  const std::vector<int64_t> plain = EpochOrder(5, 3, 1, false);
  EXPECT_EQ(plain, (std::vector<int64_t>{0, 1, 2, 3, 4}));
}

TEST_F(DatasetTest, LoaderGivesTheSameSamplesWithAnyNumberOfWorkers) {
  auto dataset = std::make_shared<const MultiViewDataset>(LoaderOptionsFor(*dataset_), *models_);
  ASSERT_GE(dataset->size(), 3);
  auto load_all = [&](int workers, int64_t begin) {
    LoaderOptions options;
    options.workers = workers;
    options.seed = 3;
    EpochLoader loader(dataset, 1, begin, options);
    std::vector<Example> examples;
    while (std::optional<Example> e = loader.Next()) examples.push_back(std::move(*e));
    EXPECT_EQ(loader.position(), dataset->size());
    return examples;
  };
  const std::vector<Example> serial = load_all(0, 0), parallel = load_all(2, 0);
  ASSERT_EQ(serial.size(), static_cast<size_t>(dataset->size()));
  ASSERT_EQ(parallel.size(), serial.size());
  const std::vector<int64_t> order = EpochOrder(dataset->size(), 1, 3, true);
  for (size_t i = 0; i < serial.size(); ++i) {
    ASSERT_TRUE(serial[i].ok()) << serial[i].error;
    ASSERT_TRUE(parallel[i].ok()) << parallel[i].error;
    EXPECT_EQ(serial[i].index, order[i]);
    EXPECT_EQ(parallel[i].index, order[i]);
    EXPECT_TRUE(
        torch::equal(serial[i].batch->input.cld_rgb_nrm, parallel[i].batch->input.cld_rgb_nrm));
    EXPECT_TRUE(torch::equal(serial[i].batch->targets.labels, parallel[i].batch->targets.labels));
    EXPECT_EQ(serial[i].sample->group, parallel[i].sample->group);
  }
  // Starting mid-epoch (a resumed run) continues with the same samples.
  const std::vector<Example> tail = load_all(1, 2);
  ASSERT_EQ(tail.size(), serial.size() - 2);
  EXPECT_EQ(tail[0].index, serial[2].index);
  EXPECT_TRUE(torch::equal(tail[0].batch->input.rgb, serial[2].batch->input.rgb));
}

TEST_F(DatasetTest, LoaderReportsUnusableSamplesAndGoesOn) {
  const std::string copy = CopyDataset("loader_bad_depth");
  const std::string depth_path = copy + "/train/000000/depth/000001.png";
  const std::string bytes = ReadText(depth_path);
  WriteText(depth_path, bytes.substr(0, bytes.size() / 3));
  auto dataset = std::make_shared<const MultiViewDataset>(LoaderOptionsFor(copy), *models_);
  LoaderOptions options;
  options.workers = 2;
  options.shuffle = false;
  EpochLoader loader(dataset, 0, 0, options);
  std::vector<Example> examples;
  while (std::optional<Example> e = loader.Next()) examples.push_back(std::move(*e));
  ASSERT_EQ(examples.size(), static_cast<size_t>(dataset->size()));
  EXPECT_FALSE(examples[0].ok());  // Group 0 holds images 0, 1, 2 of scene 0.
  EXPECT_NE(examples[0].error.find("depth/000001.png"), std::string::npos) << examples[0].error;
  EXPECT_TRUE(examples[1].ok()) << examples[1].error;
  // Collation drops the unusable one.
  const std::optional<Batch> batch = CollateExamples(examples);
  ASSERT_TRUE(batch.has_value());
  EXPECT_EQ(batch->size(), static_cast<int64_t>(examples.size()) - 1);
  EXPECT_FALSE(CollateExamples({examples[0]}).has_value());
}

TEST_F(DatasetTest, TorchDataLoaderBatchesNamedExamples) {
  auto dataset = std::make_shared<const MultiViewDataset>(LoaderOptionsFor(*dataset_), *models_);
  const std::vector<int64_t> order = EpochOrder(dataset->size(), 0, 0, false);
  auto loader = torch::data::make_data_loader(
      TorchMultiViewDataset(dataset, 0, order),
      torch::data::samplers::SequentialSampler(order.size()),
      torch::data::DataLoaderOptions().batch_size(2).workers(2).enforce_ordering(true));
  int64_t seen = 0;
  for (std::vector<Example>& examples : *loader) {
    ASSERT_LE(examples.size(), 2u);
    for (const Example& e : examples) {
      EXPECT_EQ(e.index, seen++);
      ASSERT_TRUE(e.ok()) << e.error;
      EXPECT_EQ(e.batch->input.rgb.size(1), 3);  // [B, V, 3, H, W]
    }
    const std::optional<Batch> batch = CollateExamples(examples);
    ASSERT_TRUE(batch.has_value());
    EXPECT_EQ(batch->size(), static_cast<int64_t>(examples.size()));
  }
  EXPECT_EQ(seen, dataset->size());
}

}  // namespace
}  // namespace symfm6d::data
