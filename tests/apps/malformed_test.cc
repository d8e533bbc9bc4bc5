// The malformed-input corpus (tests/malformed/manifest.txt, files in tests/malformed/files/) run
// through the real apps, as a user meets such a file: each case copies a small fixture (a BOP
// dataset from symfm6d_generate, a YCB-Video frame, a tiny trained run; made once), swaps in the
// malformed file, runs the command and requires exit code 1, exactly one error line naming the
// file and the problem, no crash or stack trace, and nothing written into the case's folder.
#include "symfm6d/core/check.h"
#include "symfm6d/mesh/mesh_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "tests/apps/app_test_util.h"

namespace {

namespace fs = std::filesystem;
using symfm6d::apps::testing_util::FreshDir;
using symfm6d::apps::testing_util::RunApp;
using symfm6d::apps::testing_util::RunResult;

const fs::path kSource = SYMFM6D_SOURCE_DIR;
const fs::path kCorpus = kSource / "tests" / "malformed";

std::string Trim(const std::string& s) {
  const size_t begin = s.find_first_not_of(" \t");
  if (begin == std::string::npos) return "";
  return s.substr(begin, s.find_last_not_of(" \t") - begin + 1);
}

std::vector<std::string> Split(const std::string& s, const std::string& separator) {
  std::vector<std::string> parts;
  size_t at = 0;
  while (true) {
    const size_t next = s.find(separator, at);
    parts.push_back(Trim(s.substr(at, next - at)));
    if (next == std::string::npos) return parts;
    at = next + separator.size();
  }
}

struct Case {
  int line = 0;
  std::string name;
  std::vector<std::string> files;   // Names in files/.
  std::vector<std::string> placed;  // Relative to the case folder; "-": the file's own name.
  std::string command;
  std::vector<std::string> expected;
};

std::vector<Case> ReadManifest() {
  std::ifstream file(kCorpus / "manifest.txt");
  EXPECT_TRUE(file.good()) << "cannot read " << (kCorpus / "manifest.txt");
  std::vector<Case> cases;
  int number = 0;
  for (std::string line; std::getline(file, line);) {
    ++number;
    if (Trim(line).empty() || Trim(line)[0] == '#') continue;
    const std::vector<std::string> fields = Split(line, " | ");
    EXPECT_EQ(fields.size(), 5u) << "manifest.txt:" << number << ": " << line;
    if (fields.size() != 5) continue;
    Case c;
    c.line = number;
    c.name = fields[0];
    if (fields[1] != "-") c.files = Split(fields[1], ",");
    c.placed = Split(fields[2], ",");
    if (c.placed.size() == 1 && c.placed[0] == "-" && !c.files.empty())
      c.placed.assign(c.files.size(), "-");
    EXPECT_EQ(c.placed.size(), std::max<size_t>(1, c.files.size()))
        << "manifest.txt:" << number << ": one place per file";
    c.command = fields[3];
    c.expected = Split(fields[4], ";");
    cases.push_back(c);
  }
  return cases;
}

void Replace(std::string* text, const std::string& from, const std::string& to) {
  for (size_t at = text->find(from); at != std::string::npos; at = text->find(from, at + to.size()))
    text->replace(at, from.size(), to);
}

// Every file below `dir` with its size and modification time: a case may not change any of it.
std::map<std::string, std::string> Snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    std::ostringstream what;
    what << (entry.is_directory() ? std::string("dir") : std::to_string(entry.file_size())) << " "
         << entry.last_write_time().time_since_epoch().count();
    files[fs::relative(entry.path(), dir).string()] = what.str();
  }
  return files;
}

// The fixture every case copies from, made once per test run: one BOP and one YCB-Video scene of
// three 160x120 views (symfm6d_generate) and a run trained for one step on the BOP one.
struct Fixture {
  fs::path root, data, ycb, run;
};

Fixture MakeFixture() {
  Fixture f;
  f.root = FreshDir("symfm6d_malformed_fixture", true);
  f.data = f.root / "data";
  f.ycb = f.root / "ycbv";
  f.run = f.root / "run";
  const RunResult generate =
      RunApp("symfm6d_generate", "--config " + (kSource / "configs/generate/main.yaml").string() +
                                     " --objects 2,13 --objects-min 2 --objects-max 2 --threads 1"
                                     " --scenes 1 --out " +
                                     f.data.string());
  EXPECT_EQ(generate.exit_code, 0) << generate.output;
  fs::remove(f.data / "preview.png");
  const RunResult ycbv =
      RunApp("symfm6d_generate", "--config " + (kSource / "configs/generate/main.yaml").string() +
                                     " --objects 2,13 --objects-min 2 --objects-max 2 --threads 1"
                                     " --scenes 1 --format ycbv --out " +
                                     f.ycb.string());
  EXPECT_EQ(ycbv.exit_code, 0) << ycbv.output;
  fs::remove(f.ycb / "preview.png");
  const RunResult train =
      RunApp("symfm6d_train",
             "--config " + (kSource / "configs/train/main.yaml").string() +
                 " --no-progress --set data.points_per_view=512 data.min_points=50 train.threads=1"
                 " eval.min_object_points=5 data.workers=0 data.val_split=none train.max_steps=1"
                 " train.epochs=1 data.dataset=" +
                 f.data.string() + " --run-dir " + f.run.string());
  EXPECT_EQ(train.exit_code, 0) << train.output;
  return f;
}

// The diagnostic lines of an app's output: "error: ..." lines, lines of spdlog's error level, and
// the problem lines symfm6d_dataset check prints after "N problem(s):".
std::vector<std::string> ErrorLines(const std::string& output) {
  std::vector<std::string> lines;
  std::istringstream stream(output);
  bool problems = false;
  for (std::string line; std::getline(stream, line);) {
    if (line.rfind("error:", 0) == 0 || line.find("[error]") != std::string::npos) {
      lines.push_back(line);
    } else if (line.find(" problem(s):") != std::string::npos) {
      problems = true;
    } else if (problems && line.rfind("  ", 0) == 0) {
      lines.push_back(line);
    }
  }
  return lines;
}

TEST(MalformedInputs, EachFailsWithOneErrorLineNamingTheFileAndWritesNothing) {
  const std::vector<Case> cases = ReadManifest();
  ASSERT_GE(cases.size(), 30u);
  const Fixture fixture = MakeFixture();
  ASSERT_TRUE(fs::exists(fixture.run / "last.pt"));

  // The fixture itself is sound: every failure below is the malformed file's.
  const RunResult bop = RunApp("symfm6d_dataset", "check " + fixture.data.string());
  ASSERT_EQ(bop.exit_code, 0) << bop.output;
  const RunResult ycb =
      RunApp("symfm6d_dataset", "check " + fixture.ycb.string() + " --format ycbv");
  ASSERT_EQ(ycb.exit_code, 0) << ycb.output;
  const fs::path good_infer = FreshDir("symfm6d_malformed_infer_ok");
  const std::string scene = (fixture.data / "train" / "000000").string();
  const RunResult infer =
      RunApp("symfm6d_infer",
             "--config " + fixture.run.string() +
                 "/config.yaml --set data.points_per_view=1024 --checkpoint " +
                 fixture.run.string() + "/last.pt --models " + fixture.data.string() + " --rgb " +
                 scene + "/rgb/000000.png --depth " + scene + "/depth/000000.png --camera " +
                 fixture.data.string() + "/camera.json --out " + good_infer.string());
  ASSERT_EQ(infer.exit_code, 0) << infer.output;
  const std::map<std::string, std::string> run_before = Snapshot(fixture.run);

  std::set<std::string> names, used_files;
  for (const Case& c : cases) {
    SCOPED_TRACE("manifest.txt:" + std::to_string(c.line) + " case " + c.name);
    EXPECT_TRUE(names.insert(c.name).second) << "duplicate case name";
    const fs::path dir = FreshDir("symfm6d_malformed/" + c.name, true);
    const bool needs_data = c.command.find("{DATA}") != std::string::npos ||
                            (!c.placed.empty() && c.placed[0].rfind("data/", 0) == 0);
    const bool needs_ycb = c.command.find("{YCB}") != std::string::npos;
    if (needs_data) fs::copy(fixture.data, dir / "data", fs::copy_options::recursive);
    if (needs_ycb) fs::copy(fixture.ycb, dir / "ycbv", fs::copy_options::recursive);
    std::string command = c.command;
    std::vector<std::string> expected = c.expected;
    for (size_t i = 0; i < c.files.size(); ++i) {
      const fs::path source = kCorpus / "files" / c.files[i];
      ASSERT_TRUE(fs::is_regular_file(source)) << source;
      used_files.insert(c.files[i]);
      const fs::path target = dir / (c.placed[i] == "-" ? c.files[i] : c.placed[i]);
      if (c.placed[i] != "-") {
        ASSERT_TRUE(fs::exists(target)) << "the fixture has no " << c.placed[i] << " to replace";
      }
      fs::create_directories(target.parent_path());
      fs::copy_file(source, target, fs::copy_options::overwrite_existing);
      const std::string key = i == 0 ? "{FILE}" : "{FILE" + std::to_string(i + 1) + "}";
      Replace(&command, key, target.string());
      for (std::string& part : expected) Replace(&part, key, target.string());
    }
    for (auto* text : {&command}) {
      Replace(text, "{DATA}", (dir / "data").string());
      Replace(text, "{YCB}", (dir / "ycbv").string());
      Replace(text, "{RUN}", fixture.run.string());
      Replace(text, "{OUT}", (dir / "out").string());
      Replace(text, "{CASE}", dir.string());
    }
    for (std::string& part : expected) {
      Replace(&part, "{RUN}", fixture.run.string());
      Replace(&part, "{CASE}", dir.string());
    }
    const std::map<std::string, std::string> before = Snapshot(dir);

    std::string output;
    if (command.rfind("ReadMesh ", 0) == 0) {  // A reader no app uses: called in-process.
      try {
        symfm6d::mesh::ReadMesh(Trim(command.substr(9)));
        ADD_FAILURE() << "ReadMesh accepted the file";
      } catch (const symfm6d::core::Error& error) {
        output = std::string("error: ") + error.what() + "\n";
      }
    } else {
      const size_t space = command.find(' ');
      const RunResult run = RunApp(command.substr(0, space), command.substr(space + 1));
      EXPECT_EQ(run.exit_code, 1) << command << "\n" << run.output;
      output = run.output;
    }
    const std::vector<std::string> errors = ErrorLines(output);
    ASSERT_EQ(errors.size(), 1u) << "expected exactly one error line\n"
                                 << command << "\n"
                                 << output;
    for (const std::string& part : expected) {
      EXPECT_NE(errors[0].find(part), std::string::npos)
          << "the error line lacks '" << part << "': " << errors[0];
    }
    for (const char* bad : {"terminate called", "what():", "Exception raised from", "Aborted",
                            "Segmentation fault", "core dumped", "Sanitizer", "runtime error:"}) {
      EXPECT_EQ(output.find(bad), std::string::npos) << "'" << bad << "' in\n" << output;
    }
    EXPECT_FALSE(fs::exists(dir / "out")) << "partial output left in " << (dir / "out");
    EXPECT_EQ(Snapshot(dir), before) << "the case folder changed: " << dir;
    fs::remove_all(dir);
  }
  EXPECT_EQ(Snapshot(fixture.run), run_before) << "a case wrote into the shared run";

  // Every corpus file is used by some case (fixtures aside).
  for (const auto& entry : fs::directory_iterator(kCorpus / "files")) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("fixture_", 0) == 0) continue;
    EXPECT_TRUE(used_files.count(name)) << "files/" << name << " is in no manifest case";
  }
}

}  // namespace
