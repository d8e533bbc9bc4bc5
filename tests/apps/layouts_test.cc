// The YCB-Video and MV-YCB layouts end to end through the apps: symfm6d_generate writes them,
// symfm6d_dataset checks and draws them, symfm6d_train and symfm6d_eval run on them
// (data.format); and symfm6d_objects, which prepares the object models of a dataset (the scanned
// meshes of scripts/fetch_scans.sh too, which symfm6d_generate --scans places in scenes).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "tests/apps/app_test_util.h"
#include "tests/mesh/scans.h"

namespace {

namespace fs = std::filesystem;
using symfm6d::apps::testing_util::FreshDir;
using symfm6d::apps::testing_util::ReadJson;
using symfm6d::apps::testing_util::RunApp;
using symfm6d::apps::testing_util::RunResult;

const std::string kSource = SYMFM6D_SOURCE_DIR;
const std::string kGenerate = "--objects 2,13,19 --objects-min 2 --objects-max 3 --threads 1 ";

TEST(Layouts, YcbVideoGenerateCheckTrainEvaluate) {
  const fs::path root = FreshDir("symfm6d_layout_ycbv", true);
  const std::string data = (root / "ycbv").string();
  const std::string generate = "--config " + kSource + "/configs/generate/main.yaml " + kGenerate +
                               "--format ycbv --out " + data;
  RunResult run = RunApp("symfm6d_generate", generate + " --scenes 2 --split train");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  // Test videos numbered from 48, as in YCB-Video.
  run = RunApp("symfm6d_generate", generate + " --scenes 1 --first-scene 48 --split test --seed 7");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  for (const char* file :
       {"data/0000/000001-meta.mat", "data/0001/000003-label.png", "data/0048/000002-depth.png",
        "dataset_config/classes.txt", "dataset_config/train_data_list.txt",
        "dataset_config/test_data_list.txt", "dataset_config/ycb_kps/024_bowl_8_kps.txt",
        "models/051_large_clamp/points.xyz", "models/models_info.json"}) {
    EXPECT_TRUE(fs::is_regular_file(fs::path(data) / file)) << file;
  }
  std::ifstream list(fs::path(data) / "dataset_config/test_data_list.txt");
  std::string first;
  std::getline(list, first);
  EXPECT_EQ(first, "data/0048/000001");

  const RunResult check = RunApp("symfm6d_dataset", "check " + data + " --format ycbv");
  ASSERT_EQ(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("3 scenes, 9 frames"), std::string::npos) << check.output;
  EXPECT_NE(check.output.find("no problems found"), std::string::npos) << check.output;
  // Label images give no visible fraction: unknown, not 1.00.
  EXPECT_NE(check.output.find(" | n/a |"), std::string::npos) << check.output;
  EXPECT_EQ(check.output.find("| 1.00 |"), std::string::npos) << check.output;

  const std::string config = "--config " + kSource +
                             "/configs/train/main.yaml --no-progress --set data.format=ycbv "
                             "data.dataset=" +
                             data +
                             " data.points_per_view=512 data.min_points=50 train.threads=1 "
                             "eval.min_object_points=5 ";
  const std::string run_dir = (root / "run").string();
  run = RunApp("symfm6d_train", config + "train.max_steps=1 --run-dir " + run_dir);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  ASSERT_TRUE(fs::is_regular_file(fs::path(run_dir) / "last.pt"));
  EXPECT_NE(run.output.find("training without validation"), std::string::npos) << run.output;
  const std::string eval_dir = (root / "eval").string();
  run = RunApp("symfm6d_eval", config + "--checkpoint " + run_dir + "/last.pt --out " + eval_dir);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json metrics = ReadJson(fs::path(eval_dir) / "metrics.json");
  // The test video's frames 1-3 form one group; its objects are scored by their class names.
  EXPECT_EQ(metrics["run"]["split"], "test");
  EXPECT_EQ(metrics["run"]["groups"], 1);
  EXPECT_EQ(metrics["run"]["matching"], "ycbv");  // eval.matching auto on YCB-Video data.
  EXPECT_EQ(metrics["run"]["eval_points"].get<std::string>().rfind("points.xyz, all points (", 0),
            0u)
      << metrics["run"].dump();
  ASSERT_FALSE(metrics["classes"].empty()) << metrics.dump();
  EXPECT_GT(metrics["all"]["instances"].get<int>(), 0);
  for (const auto& row : metrics["classes"]) {
    const std::string name = row["name"];
    EXPECT_TRUE(name == "003_cracker_box" || name == "024_bowl" || name == "051_large_clamp")
        << name;
  }

  // A damaged frame: check names it, and exits 1.
  fs::remove(fs::path(data) / "data/0001/000002-depth.png");
  const RunResult bad = RunApp("symfm6d_dataset", "check " + data + " --format ycbv");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("data/0001/000002-depth.png"), std::string::npos) << bad.output;
}

TEST(Layouts, MvYcbGenerateCheckShow) {
  const fs::path root = FreshDir("symfm6d_layout_mvycb", true);
  const std::string data = (root / "mvycb").string();
  // Cameras within MV-YCB's ~1 m depth range.
  {
    std::ofstream config(root / "close.yaml");
    config << "rig:\n  type: symmovcam\n  min_distance_m: 0.45\n  max_distance_m: 0.6\n"
              "placement:\n  area_x: 0.3\n  area_y: 0.3\n";
  }
  const std::string generate = "--config " + (root / "close.yaml").string() + " " + kGenerate +
                               "--format mvycb --out " + data;
  RunResult run = RunApp("symfm6d_generate", generate + " --scenes 2 --split train");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(run.output.find("further and are written as missing"), std::string::npos) << run.output;
  for (const char* file :
       {"data/sequence000000000/images/frame0050.jpg", "data/sequence000000001/depth/depth0053.png",
        "data/sequence000000000/segment/segment0052.png",
        "data/sequence000000001/poses/pose0051.yaml", "dataset_config/classes_with_numbers.txt",
        "image_sets/train.txt", "obj_kps/bowl_8_kps.txt", "obj_kps/large_clamp_corners.txt"}) {
    EXPECT_TRUE(fs::is_regular_file(fs::path(data) / file)) << file;
  }
  const RunResult check = RunApp("symfm6d_dataset", "check " + data + " --format mvycb");
  ASSERT_EQ(check.exit_code, 0) << check.output;
  EXPECT_NE(check.output.find("2 scenes, 8 frames"), std::string::npos) << check.output;
  EXPECT_NE(check.output.find("no problems found"), std::string::npos) << check.output;

  const fs::path png = root / "sample.png";
  run = RunApp("symfm6d_dataset", "show " + data +
                                      " --format mvycb --scene 1 --images 50,51,52 "
                                      "--points-per-view 512 --out " +
                                      png.string());
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_GT(fs::file_size(png), 10000u);

  // The SymMovCam camera is fixed: another image size is refused before anything is written.
  const fs::path other = root / "other";
  const RunResult refused =
      RunApp("symfm6d_generate",
             kGenerate + "--format mvycb --width 320 --height 240 --out " + other.string());
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.output.find("needs 640x480"), std::string::npos) << refused.output;
  EXPECT_FALSE(fs::exists(other));

  // A pose file with a non-rigid matrix: check names the file.
  {
    std::ofstream pose(fs::path(data) / "data/sequence000000001/poses/pose0052.yaml");
    pose << "cam:\n  - [2, 0, 0, 0]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n  - [0, 0, 0, 1]\n";
  }
  const RunResult bad = RunApp("symfm6d_dataset", "check " + data + " --format mvycb");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("sequence000000001/poses/pose0052.yaml"), std::string::npos)
      << bad.output;
}

// symfm6d_objects: the built-in objects written as a model set, read back as a folder of
// meshes in millimetres, their symmetries found again, keypoints where training reads them.
TEST(Objects, BuiltinThenPrepareFindsTheSymmetriesAgain) {
  const fs::path root = FreshDir("symfm6d_objects_app", true);
  const std::string builtin = (root / "builtin").string(), mine = (root / "mine").string();
  RunResult run = RunApp("symfm6d_objects", "builtin --objects 2,13,19 --out " + builtin);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  run = RunApp("symfm6d_objects",
               "prepare " + builtin + "/models --scale 0.001 --discover-symmetries --out " + mine);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json truth = ReadJson(fs::path(builtin) / "models/models_info.json");
  const nlohmann::json found = ReadJson(fs::path(mine) / "models/models_info.json");
  // The printed box has none, the bowl a continuous axis, the clamp one two-fold rotation.
  EXPECT_FALSE(found["2"].contains("symmetries_continuous") ||
               found["2"].contains("symmetries_discrete"))
      << found["2"].dump();
  ASSERT_TRUE(found["13"].contains("symmetries_continuous")) << found["13"].dump();
  const auto& axis = found["13"]["symmetries_continuous"][0]["axis"];
  const auto& true_axis = truth["13"]["symmetries_continuous"][0]["axis"];
  double dot = 0;
  for (int i = 0; i < 3; ++i) dot += axis[i].get<double>() * true_axis[i].get<double>();
  EXPECT_GT(std::abs(dot), std::cos(1.0 * M_PI / 180));  // Within 1 degree.
  ASSERT_TRUE(found["19"].contains("symmetries_discrete")) << found["19"].dump();
  EXPECT_EQ(found["19"]["symmetries_discrete"].size(), 1u);
  EXPECT_NEAR(found["13"]["diameter"].get<double>(), truth["13"]["diameter"].get<double>(), 0.5);
  // Keypoints under the loader's and the reference's names, 8 lines each.
  for (const fs::path& file : {fs::path(mine) / "models/kps/obj_000019_8_kps.txt",
                               fs::path(mine) / "kps/obj_000019_8_kps.txt"}) {
    std::ifstream in(file);
    int lines = 0;
    for (std::string line; std::getline(in, line);) lines += !line.empty();
    EXPECT_EQ(lines, 8) << file;
  }
  // Bad input: a folder without meshes, a bad scale.
  fs::create_directories(root / "empty");
  run = RunApp("symfm6d_objects",
               "prepare " + (root / "empty").string() + " --out " + (root / "x").string());
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find((root / "empty").string()), std::string::npos) << run.output;
  run = RunApp("symfm6d_objects",
               "prepare " + builtin + "/models --scale 0 --out " + (root / "x").string());
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find("--scale"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(root / "x"));
}

// The scans of scripts/fetch_scans.sh: prepared at a given size (any input units), textured,
// asymmetric; and placed in scenes by symfm6d_generate (config key objects.scans) with ids from 25.
TEST(Objects, ScansArePreparedAtTheirSizeAndPlacedInScenes) {
  namespace scans = symfm6d::mesh::testing;
  for (const std::string& file : scans::ScanFiles()) {
    ASSERT_TRUE(scans::MissingScan(file).empty()) << scans::MissingScan(file);
  }
  const fs::path root = FreshDir("symfm6d_objects_scans", true);
  const std::string models = (root / "models").string();
  RunResult run =
      RunApp("symfm6d_objects",
             "prepare " + scans::ScansDir() + " --size-cm 8 --keypoint-method fps --out " + models);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json info = ReadJson(fs::path(models) / "models/models_info.json");
  ASSERT_EQ(info.size(), scans::ScanFiles().size()) << info.dump();
  for (const auto& [id, record] : info.items()) {
    const double longest = std::max({record["size_x"].get<double>(), record["size_y"].get<double>(),
                                     record["size_z"].get<double>()});
    EXPECT_NEAR(longest, 80, 2) << id;
    EXPECT_FALSE(record.contains("symmetries_continuous") ||
                 record.contains("symmetries_discrete"));
    EXPECT_TRUE(fs::exists(fs::path(models) / ("models/obj_00000" + id + ".png"))) << id;
  }
  const std::string scenes = (root / "scenes").string();
  {  // The scans named in the scene config (objects.scans), not by --scans.
    std::ofstream config(root / "scans.yaml");
    config << "width: 320\nheight: 240\nplacement: {objects_min: 3, objects_max: 3}\n"
              "objects: {scans: \""
           << scans::ScansDir() << "\", ids: [25, 26, 27]}\n";
  }
  run = RunApp("symfm6d_generate", "--out " + scenes + " --config " +
                                       (root / "scans.yaml").string() + " --threads 1 --scenes 1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json gt = ReadJson(fs::path(scenes) / "train/000000/scene_gt.json");
  std::set<int> ids;
  for (const auto& [view, objects] : gt.items()) {
    for (const auto& object : objects) ids.insert(object["obj_id"].get<int>());
  }
  EXPECT_EQ(ids, (std::set<int>{25, 26, 27})) << gt.dump();
  const nlohmann::json scene_models = ReadJson(fs::path(scenes) / "models/models_info.json");
  EXPECT_NEAR(scene_models["26"]["size_x"].get<double>(), 120, 2);  // The bunny: x is longest.
  // Bad input: both unit options, a missing scan folder, a size off the table-top range.
  run = RunApp("symfm6d_objects", "prepare " + scans::ScansDir() +
                                      " --size-cm 8 --scale 0.001 --out " + (root / "x").string());
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.output.find("--scale"), std::string::npos) << run.output;
  run = RunApp("symfm6d_generate", "--out " + (root / "y").string() + " --scenes 1 --scans " +
                                       (root / "no_scans").string());
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find("fetch_scans.sh"), std::string::npos) << run.output;
  run = RunApp("symfm6d_generate", "--out " + (root / "y").string() + " --scenes 1 --scans " +
                                       scans::ScansDir() + " --scan-size-cm 30");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_NE(run.output.find("--scan-size-cm"), std::string::npos) << run.output;
}

}  // namespace
