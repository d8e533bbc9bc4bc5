#include "symfm6d/mesh/mesh_io.h"

#include "symfm6d/core/check.h"
#include "symfm6d/mesh/builtin_objects.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/mesh/test_meshes.h"

namespace symfm6d::mesh {
namespace {

namespace fs = std::filesystem;

class MeshIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("symfm6d_mesh_io_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  static std::string Slurp(const std::string& path) {
    std::ifstream file(path);
    std::stringstream s;
    s << file.rdbuf();
    return s.str();
  }
  static void Spit(const std::string& path, const std::string& text) {
    std::ofstream(path) << text;
  }
  // Expects ReadMesh(path) to throw a core::Error whose message contains every `parts`.
  static void ExpectReadError(const std::string& path, const std::vector<std::string>& parts) {
    try {
      ReadMesh(path);
      ADD_FAILURE() << path << ": expected an error";
    } catch (const core::Error& e) {
      for (const std::string& part : parts) {
        EXPECT_NE(std::string(e.what()).find(part), std::string::npos)
            << "message '" << e.what() << "' lacks '" << part << "'";
      }
    }
  }
  static void ExpectSameMesh(const Mesh& a, const Mesh& b, double tolerance) {
    ASSERT_EQ(a.num_vertices(), b.num_vertices());
    ASSERT_EQ(a.num_faces(), b.num_faces());
    EXPECT_LE((a.vertices - b.vertices).cwiseAbs().maxCoeff(), tolerance);
    EXPECT_EQ(a.faces, b.faces);
    ASSERT_EQ(a.has_uvs(), b.has_uvs());
    if (a.has_uvs()) {
      EXPECT_LE((a.uvs - b.uvs).cwiseAbs().maxCoeff(), 1e-6);
    }
    ASSERT_TRUE(b.has_normals());
    if (a.has_normals()) {
      EXPECT_LE((a.normals - b.normals).cwiseAbs().maxCoeff(), 1e-6);
    }
    ASSERT_EQ(a.has_texture(), b.has_texture());
    if (a.has_texture()) {
      ASSERT_EQ(a.texture.size(), b.texture.size());
      EXPECT_EQ(cv::norm(a.texture, b.texture, cv::NORM_INF), 0.0);
    }
  }

  fs::path dir_;
};

TEST_F(MeshIoTest, PlyRoundTripKeepsVerticesFacesUvsAndTexture) {
  const Mesh cube = testing::MakeCube(0.123, true, Eigen::Vector3d(0.01, -0.02, 0.3));
  WriteMesh(cube, Path("cube.ply"));
  EXPECT_TRUE(fs::exists(Path("cube.png")));
  EXPECT_FALSE(fs::exists(Path("cube.ply.tmp")));
  const std::string text = Slurp(Path("cube.ply"));
  EXPECT_NE(text.find("comment TextureFile cube.png"), std::string::npos);
  EXPECT_NE(text.find("property float texture_u"), std::string::npos);
  ExpectSameMesh(cube, ReadMesh(Path("cube.ply")), 1e-6);
}

TEST_F(MeshIoTest, ObjRoundTripKeepsVerticesFacesUvsAndTexture) {
  const Mesh cube = testing::MakeCube(0.2, true, Eigen::Vector3d(-0.5, 0.25, 0.125));
  WriteMesh(cube, Path("cube.obj"));
  EXPECT_TRUE(fs::exists(Path("cube.mtl")));
  EXPECT_TRUE(fs::exists(Path("cube.png")));
  EXPECT_NE(Slurp(Path("cube.mtl")).find("map_Kd cube.png"), std::string::npos);
  ExpectSameMesh(cube, ReadMesh(Path("cube.obj")), 1e-6);
}

TEST_F(MeshIoTest, UntexturedRoundTrip) {
  const Mesh cube = testing::MakeCube(0.05, false);
  WriteMesh(cube, Path("plain.obj"));
  WriteMesh(cube, Path("plain.ply"));
  EXPECT_FALSE(fs::exists(Path("plain.png")));
  ExpectSameMesh(cube, ReadMesh(Path("plain.obj")), 1e-6);
  ExpectSameMesh(cube, ReadMesh(Path("plain.ply")), 1e-6);
}

TEST_F(MeshIoTest, BopPlyIsInMillimetres) {
  const Mesh cube = testing::MakeCube(0.1, true, Eigen::Vector3d(0.01, 0, 0));
  WriteBopPly(cube, Path("obj_000001.ply"));
  const std::string text = Slurp(Path("obj_000001.ply"));
  EXPECT_NE(text.find("comment TextureFile obj_000001.png"), std::string::npos);
  EXPECT_NE(text.find("property float nx"), std::string::npos);
  // The first vertex line after the header holds the first vertex in mm.
  std::istringstream data(text.substr(text.find("end_header") + 11));
  double x, y, z;
  data >> x >> y >> z;
  EXPECT_NEAR(x, 1000 * cube.vertices(0, 0), 1e-4);
  EXPECT_NEAR(y, 1000 * cube.vertices(1, 0), 1e-4);
  EXPECT_NEAR(z, 1000 * cube.vertices(2, 0), 1e-4);
  ExpectSameMesh(cube, ReadBopPly(Path("obj_000001.ply")), 1e-6);
  const Mesh in_mm = ReadMesh(Path("obj_000001.ply"));
  EXPECT_NEAR(in_mm.vertices(0, 0), 1000 * cube.vertices(0, 0), 1e-4);
  EXPECT_THROW(WriteBopPly(cube, Path("model.obj")), core::Error);
}

TEST_F(MeshIoTest, BuiltinObjectRoundTripsThroughBothFormats) {
  BuiltinOptions options;
  options.segments = 16;
  options.texture_size = 64;
  const BuiltinObject mug = BuiltinObjectById(14, options);
  for (const std::string name : {"mug.obj", "mug.ply"}) {
    WriteMesh(mug.mesh, Path(name));
    const Mesh back = ReadMesh(Path(name));
    // Built-in meshes are compact (CompactVertices): they come back index for index.
    ExpectSameMesh(mug.mesh, back, 1e-6);
    EXPECT_EQ(back.num_faces(), mug.mesh.num_faces()) << name;
    EXPECT_NEAR(SurfaceArea(back), SurfaceArea(mug.mesh), 1e-9) << name;
    const BoundingBox a = ComputeBoundingBox(mug.mesh), b = ComputeBoundingBox(back);
    EXPECT_LE((a.min - b.min).cwiseAbs().maxCoeff(), 1e-6) << name;
    EXPECT_LE((a.max - b.max).cwiseAbs().maxCoeff(), 1e-6) << name;
    EXPECT_EQ(cv::norm(back.texture, mug.mesh.texture, cv::NORM_INF), 0.0) << name;
  }
}

TEST_F(MeshIoTest, ObjWithSeveralObjectsIsMerged) {
  Spit(Path("two.obj"),
       "o first\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
       "o second\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\nf 4 5 7 6\n");
  const Mesh mesh = ReadMesh(Path("two.obj"), 0.5);
  EXPECT_EQ(mesh.num_vertices(), 7);
  EXPECT_EQ(mesh.num_faces(), 3);  // The quad is triangulated.
  EXPECT_FALSE(mesh.has_uvs());
  EXPECT_TRUE(mesh.has_normals());
  EXPECT_NEAR(ComputeBoundingBox(mesh).max.z(), 0.5, 1e-12);
  EXPECT_NEAR(SurfaceArea(mesh), 0.25 * (0.5 + 1.0), 1e-9);
}

TEST_F(MeshIoTest, OffFilesOfScansAreRead) {
  Spit(Path("tetra.off"),
       "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n"
       "3 0 3 2\n3 1 2 3\n");
  const Mesh mesh = ReadMesh(Path("tetra.off"));
  EXPECT_EQ(mesh.num_faces(), 4);
  EXPECT_NEAR(Diameter(mesh), std::sqrt(2.0), 1e-12);
}

TEST_F(MeshIoTest, MissingAndEmptyFilesNameTheFile) {
  ExpectReadError(Path("nothing.ply"), {Path("nothing.ply"), "does not exist"});
  Spit(Path("empty.ply"), "");
  ExpectReadError(Path("empty.ply"), {Path("empty.ply"), "empty"});
  Spit(Path("empty.obj"), "");
  ExpectReadError(Path("empty.obj"), {Path("empty.obj"), "empty"});
  Spit(Path("comments.obj"), "# nothing here\n");
  ExpectReadError(Path("comments.obj"), {Path("comments.obj")});
  Spit(Path("garbage.ply"), "this is not a ply file\n");
  ExpectReadError(Path("garbage.ply"), {Path("garbage.ply")});
}

TEST_F(MeshIoTest, PointCloudHasNoFaces) {
  Spit(Path("cloud.ply"),
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
       "property float z\nend_header\n0 0 0\n1 0 0\n0 1 0\n");
  ExpectReadError(Path("cloud.ply"), {Path("cloud.ply"), "no faces"});
  Spit(Path("cloud.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  ExpectReadError(Path("cloud.obj"), {Path("cloud.obj"), "no faces"});
}

TEST_F(MeshIoTest, TruncatedPlyIsAnError) {
  WriteMesh(testing::MakeCube(0.1, false), Path("cube.ply"));
  const std::string text = Slurp(Path("cube.ply"));
  // Cut in the face list and in the vertex list.
  for (const size_t keep : {text.size() - 20, text.find("end_header") + 200}) {
    Spit(Path("cut.ply"), text.substr(0, keep));
    ExpectReadError(Path("cut.ply"), {Path("cut.ply"), "truncated"});
  }
  Spit(Path("header.ply"), text.substr(0, text.find("end_header") - 5));
  ExpectReadError(Path("header.ply"), {Path("header.ply"), "truncated"});
}

// Inputs found by fuzz/fuzz_mesh_ply: assimp looped forever on the first two and aborted the
// process (a failed assertion in its Triangulate step) on the third.
TEST_F(MeshIoTest, CorruptPlyHeadersAreErrors) {
  const std::string triangle =
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n"
      "3 0 1 2\n";
  Spit(Path("type.ply"),
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
       "property floamat y\nproperty float z\n" +
           triangle);
  ExpectReadError(Path("type.ply"), {Path("type.ply"), "'floamat'", "not a PLY type"});
  Spit(Path("line.ply"),
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
       "property float y\nprM\xff\xffty float z\n" +
           triangle);
  ExpectReadError(Path("line.ply"), {Path("line.ply"), "PLY header line"});
  Spit(Path("format.ply"),
       "ply\nformat ascli 1.0\nelement vertex 3\nproperty float x\n"
       "property float y\nproperty float z\n" +
           triangle);
  ExpectReadError(Path("format.ply"), {Path("format.ply"), "'ascli'"});
  std::string binary =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
      "pvoperty float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  const float xyz[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  binary.append(reinterpret_cast<const char*>(xyz), sizeof(xyz));
  const unsigned char face[13] = {3, 0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0};
  binary.append(reinterpret_cast<const char*>(face), sizeof(face));
  Spit(Path("binary.ply"), binary);
  ExpectReadError(Path("binary.ply"), {Path("binary.ply")});
  // A face index past the vertices.
  Spit(Path("index.ply"),
       "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
       "property float y\nproperty float z\nelement face 1\n"
       "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n"
       "0 1 0\n3 0 1 7\n");
  ExpectReadError(Path("index.ply"), {Path("index.ply")});
}

TEST_F(MeshIoTest, MissingTextureOrMaterialIsAnError) {
  const Mesh cube = testing::MakeCube();
  WriteMesh(cube, Path("a.obj"));
  fs::remove(Path("a.png"));
  ExpectReadError(Path("a.obj"), {Path("a.obj"), "a.png", "does not exist"});
  WriteMesh(cube, Path("b.obj"));
  fs::remove(Path("b.mtl"));
  ExpectReadError(Path("b.obj"), {Path("b.obj"), "b.mtl", "does not exist"});
  WriteMesh(cube, Path("c.ply"));
  fs::remove(Path("c.png"));
  ExpectReadError(Path("c.ply"), {Path("c.ply"), "c.png", "does not exist"});
}

TEST_F(MeshIoTest, WritingChecksTheMeshAndTheExtension) {
  EXPECT_THROW(WriteMesh(Mesh(), Path("x.ply")), core::Error);
  EXPECT_THROW(WriteMesh(testing::MakeCube(), Path("x.stl")), core::Error);
  EXPECT_FALSE(fs::exists(Path("x.ply")));
  EXPECT_THROW(WriteMesh(testing::MakeCube(), "/proc/forbidden/x.ply"), core::Error);
}

}  // namespace
}  // namespace symfm6d::mesh
