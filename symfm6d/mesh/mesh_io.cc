#include "symfm6d/mesh/mesh_io.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/logging.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

namespace symfm6d::mesh {
namespace {

namespace fs = std::filesystem;

std::string Lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

std::string ReadWholeFile(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  SYMFM6D_CHECK(file.good(), path, ": cannot open file");
  std::ostringstream buffer;
  buffer << file.rdbuf();
  return buffer.str();
}

// What a PLY header declares; used to detect truncated files, which assimp may load partially.
struct PlyHeader {
  bool ascii = true;
  long long num_vertices = 0;
  long long num_faces = 0;
  long long vertex_bytes = 0;    // Binary: bytes per vertex (scalar properties only).
  long long min_face_bytes = 0;  // Binary: bytes of a triangle face.
  size_t data_offset = 0;
};

int PlyTypeSize(const std::string& type) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" ||
      type == "float32") {
    return 4;
  }
  if (type == "double" || type == "float64") return 8;
  return 0;
}

PlyHeader ParsePlyHeader(const std::string& content, const std::string& path) {
  PlyHeader header;
  SYMFM6D_CHECK(content.rfind("ply", 0) == 0, path, ": not a PLY file (no 'ply' magic)");
  // end_header on a line of its own. assimp's PLY loader can loop forever on a header it does
  // not understand, so every header line is checked here.
  size_t end = content.find("\nend_header");
  while (end != std::string::npos) {
    const size_t after = end + 11;
    if (after == content.size() || content[after] == '\n' || content[after] == '\r') break;
    end = content.find("\nend_header", after);
  }
  SYMFM6D_CHECK(end != std::string::npos, path, ": truncated PLY header (no end_header)");
  ++end;
  header.data_offset = content.find('\n', end);
  header.data_offset =
      header.data_offset == std::string::npos ? content.size() : header.data_offset + 1;
  std::istringstream lines(content.substr(0, end));
  std::string line, current;
  bool first = true;
  while (std::getline(lines, line)) {
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (first) {
      SYMFM6D_CHECK(keyword == "ply", path, ": not a PLY file (no 'ply' magic)");
      first = false;
      continue;
    }
    SYMFM6D_CHECK(keyword == "format" || keyword == "element" || keyword == "property" ||
                      keyword == "comment" || keyword == "obj_info" || keyword.empty(),
                  path, ": PLY header line '", line,
                  "' is not format, element, property or "
                  "comment");
    if (keyword == "format") {
      std::string format;
      words >> format;
      SYMFM6D_CHECK(
          format == "ascii" || format == "binary_little_endian" || format == "binary_big_endian",
          path, ": PLY format '", format, "' is not ascii or binary");
      header.ascii = format == "ascii";
    } else if (keyword == "element") {
      long long count = -1;
      words >> current >> count;
      SYMFM6D_CHECK(!current.empty() && count >= 0, path, ": PLY header line '", line,
                    "' is not 'element NAME COUNT'");
      if (current == "vertex") header.num_vertices = count;
      if (current == "face") header.num_faces = count;
    } else if (keyword == "property") {
      // Unknown types are rejected here: assimp's binary PLY loader loops forever on them.
      auto check_type = [&](const std::string& name) {
        SYMFM6D_CHECK(PlyTypeSize(name) > 0, path, ": PLY property type '", name, "' in line '",
                      line, "' is not a PLY type");
      };
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type, index_type;
        words >> count_type >> index_type;
        check_type(count_type);
        check_type(index_type);
        if (current == "face") {
          header.min_face_bytes += PlyTypeSize(count_type) + 3 * PlyTypeSize(index_type);
        }
      } else if (current == "vertex") {
        check_type(type);
        header.vertex_bytes += PlyTypeSize(type);
      } else {
        check_type(type);
        if (current == "face") header.min_face_bytes += PlyTypeSize(type);
      }
    }
  }
  return header;
}

void CheckPlyComplete(const std::string& path) {
  const std::string content = ReadWholeFile(path);
  const PlyHeader header = ParsePlyHeader(content, path);
  SYMFM6D_CHECK(header.num_vertices > 0, path, ": PLY declares no vertices (empty mesh)");
  SYMFM6D_CHECK(header.num_faces > 0, path, ": PLY declares no faces (a point cloud, not a mesh)");
  if (header.ascii) {
    long long data_lines = 0;
    std::istringstream data(content.substr(header.data_offset));
    std::string line;
    while (std::getline(data, line)) {
      if (line.find_first_not_of(" \t\r") != std::string::npos) ++data_lines;
    }
    SYMFM6D_CHECK(header.num_vertices <= data_lines && header.num_faces <= data_lines &&
                      data_lines - header.num_vertices >= header.num_faces,
                  path, ": truncated PLY: the header declares ", header.num_vertices,
                  " vertices and ", header.num_faces, " faces but the file has only ", data_lines,
                  " data lines");
  } else {
    const long long have = static_cast<long long>(content.size() - header.data_offset);
    // Counts larger than the file's bytes cannot fit (and would overflow the products below).
    SYMFM6D_CHECK(header.num_vertices <= have && header.num_faces <= have, path,
                  ": truncated binary PLY: the header declares ", header.num_vertices,
                  " vertices and ", header.num_faces, " faces, but only ", have, " bytes follow");
    const long long needed =
        header.num_vertices * header.vertex_bytes + header.num_faces * header.min_face_bytes;
    SYMFM6D_CHECK(have >= needed, path, ": truncated binary PLY: the header declares ",
                  header.num_vertices, " vertices and ", header.num_faces,
                  " faces, which need at least ", needed, " bytes, but only ", have, " follow");
  }
}

// OBJ: counts vertices and faces (assimp's messages for an OBJ without them are obscure) and
// checks the material libraries, whose absence assimp only logs.
void CheckObj(const std::string& path) {
  std::ifstream file(path);
  std::string line;
  long long num_vertices = 0, num_faces = 0;
  std::vector<std::string> libraries;
  while (std::getline(file, line)) {
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    num_vertices += keyword == "v";
    num_faces += keyword == "f";
    if (keyword != "mtllib") continue;
    std::string name;
    std::getline(words >> std::ws, name);
    while (!name.empty() && std::isspace(static_cast<unsigned char>(name.back()))) name.pop_back();
    const fs::path library = fs::path(path).parent_path() / name;
    SYMFM6D_CHECK(fs::exists(library), path, ": material library '", name,
                  "' does not exist (looked for ", library.string(), ")");
  }
  SYMFM6D_CHECK(num_vertices > 0, path, ": mesh is empty (no 'v' lines)");
  SYMFM6D_CHECK(num_faces > 0, path, ": mesh has no faces (", num_vertices,
                " vertices, no 'f' lines)");
}

cv::Mat LoadTexture(const aiScene& scene, const aiString& name, const std::string& model_path) {
  const std::string texture_name = name.C_Str();
  if (const aiTexture* embedded = scene.GetEmbeddedTexture(name.C_Str())) {
    cv::Mat image;
    if (embedded->mHeight == 0) {
      const cv::Mat bytes(1, static_cast<int>(embedded->mWidth), CV_8UC1,
                          const_cast<aiTexel*>(embedded->pcData));
      image = cv::imdecode(bytes, cv::IMREAD_COLOR);
    } else {
      cv::Mat bgra(static_cast<int>(embedded->mHeight), static_cast<int>(embedded->mWidth), CV_8UC4,
                   const_cast<aiTexel*>(embedded->pcData));
      cv::cvtColor(bgra, image, cv::COLOR_BGRA2BGR);
    }
    SYMFM6D_CHECK(!image.empty(), model_path, ": cannot decode embedded texture '", texture_name,
                  "'");
    return image;
  }
  fs::path texture_path(texture_name);
  if (texture_path.is_relative()) texture_path = fs::path(model_path).parent_path() / texture_path;
  SYMFM6D_CHECK(fs::exists(texture_path), model_path, ": texture '", texture_name,
                "' does not exist (looked for ", texture_path.string(), ")");
  cv::Mat image = cv::imread(texture_path.string(), cv::IMREAD_COLOR);
  SYMFM6D_CHECK(!image.empty(), model_path, ": cannot read texture image ", texture_path.string());
  return image;
}

std::string Stem(const std::string& path) { return fs::path(path).stem().string(); }

std::string FormatNumber(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.9g", value);
  return buffer;
}

std::string PlyText(const Mesh& mesh,
                    const Eigen::Matrix3Xd& normals,
                    double scale,
                    const std::string& texture_file) {
  std::ostringstream out;
  out << "ply\nformat ascii 1.0\n";
  out << "comment Created by symfm6d\n";
  if (!texture_file.empty()) out << "comment TextureFile " << texture_file << "\n";
  out << "element vertex " << mesh.num_vertices() << "\n";
  out << "property float x\nproperty float y\nproperty float z\n";
  if (normals.cols() > 0) out << "property float nx\nproperty float ny\nproperty float nz\n";
  if (mesh.has_uvs()) out << "property float texture_u\nproperty float texture_v\n";
  out << "element face " << mesh.num_faces() << "\n";
  out << "property list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < mesh.num_vertices(); ++i) {
    out << FormatNumber(scale * mesh.vertices(0, i)) << ' '
        << FormatNumber(scale * mesh.vertices(1, i)) << ' '
        << FormatNumber(scale * mesh.vertices(2, i));
    if (normals.cols() > 0) {
      out << ' ' << FormatNumber(normals(0, i)) << ' ' << FormatNumber(normals(1, i)) << ' '
          << FormatNumber(normals(2, i));
    }
    if (mesh.has_uvs()) {
      out << ' ' << FormatNumber(mesh.uvs(0, i)) << ' ' << FormatNumber(mesh.uvs(1, i));
    }
    out << '\n';
  }
  for (int f = 0; f < mesh.num_faces(); ++f) {
    out << "3 " << mesh.faces(0, f) << ' ' << mesh.faces(1, f) << ' ' << mesh.faces(2, f) << '\n';
  }
  return out.str();
}

std::string ObjText(const Mesh& mesh,
                    const Eigen::Matrix3Xd& normals,
                    double scale,
                    const std::string& material_file) {
  std::ostringstream out;
  out << "# Created by symfm6d\n";
  if (!material_file.empty()) out << "mtllib " << material_file << "\n";
  for (int i = 0; i < mesh.num_vertices(); ++i) {
    out << "v " << FormatNumber(scale * mesh.vertices(0, i)) << ' '
        << FormatNumber(scale * mesh.vertices(1, i)) << ' '
        << FormatNumber(scale * mesh.vertices(2, i)) << '\n';
  }
  for (int i = 0; i < mesh.uvs.cols(); ++i) {
    out << "vt " << FormatNumber(mesh.uvs(0, i)) << ' ' << FormatNumber(mesh.uvs(1, i)) << '\n';
  }
  for (int i = 0; i < normals.cols(); ++i) {
    out << "vn " << FormatNumber(normals(0, i)) << ' ' << FormatNumber(normals(1, i)) << ' '
        << FormatNumber(normals(2, i)) << '\n';
  }
  if (!material_file.empty()) out << "usemtl material_0\n";
  const bool uv = mesh.has_uvs(), n = normals.cols() > 0;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    out << 'f';
    for (int k = 0; k < 3; ++k) {
      const int index = mesh.faces(k, f) + 1;
      out << ' ' << index;
      if (uv && n) {
        out << '/' << index << '/' << index;
      } else if (uv) {
        out << '/' << index;
      } else if (n) {
        out << "//" << index;
      }
    }
    out << '\n';
  }
  return out.str();
}

}  // namespace

Mesh ReadMesh(const std::string& path, double unit_scale) {
  SYMFM6D_CHECK(std::isfinite(unit_scale) && unit_scale > 0, path,
                ": unit_scale must be positive, got ", unit_scale);
  SYMFM6D_CHECK(fs::exists(path), path, ": mesh file does not exist");
  SYMFM6D_CHECK(fs::is_regular_file(path), path, ": not a regular file");
  SYMFM6D_CHECK(fs::file_size(path) > 0, path, ": mesh file is empty (0 bytes)");
  const std::string extension = Lower(fs::path(path).extension().string());
  if (extension == ".ply") CheckPlyComplete(path);
  if (extension == ".obj") CheckObj(path);

  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // Loaded without post-processing first, validated (ValidateDataStructure rejects faces without
  // indices, indices past the vertices, ...) and each mesh's primitive types recomputed from its
  // faces: assimp's loaders can set them wrongly for a corrupt file, and Triangulate then fails
  // an assertion, which aborts the process.
  const aiScene* loaded = importer.ReadFile(path, aiProcess_ValidateDataStructure);
  SYMFM6D_CHECK(loaded != nullptr, path, ": cannot read mesh (", importer.GetErrorString(), ")");
  for (unsigned m = 0; m < loaded->mNumMeshes; ++m) {
    aiMesh* part = loaded->mMeshes[m];
    unsigned types = 0;
    for (unsigned f = 0; f < part->mNumFaces; ++f) {
      const unsigned n = part->mFaces[f].mNumIndices;
      SYMFM6D_CHECK(n > 0, path, ": face ", f, " of mesh ", m, " has no vertices");
      types |= n == 1   ? aiPrimitiveType_POINT
               : n == 2 ? aiPrimitiveType_LINE
               : n == 3 ? aiPrimitiveType_TRIANGLE
                        : aiPrimitiveType_POLYGON;
    }
    part->mPrimitiveTypes = types;
  }
  const aiScene* scene = importer.ApplyPostProcessing(
      aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_PreTransformVertices);
  SYMFM6D_CHECK(scene != nullptr, path, ": cannot read mesh (", importer.GetErrorString(), ")");
  SYMFM6D_CHECK(!(scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE), path, ": incomplete scene (",
                importer.GetErrorString(), ")");

  // Concatenate every mesh's triangles.
  long long num_vertices = 0, num_triangles = 0;
  bool any_uvs = false, all_normals = true;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* part = scene->mMeshes[m];
    num_vertices += part->mNumVertices;
    for (unsigned f = 0; f < part->mNumFaces; ++f)
      num_triangles += part->mFaces[f].mNumIndices == 3;
    any_uvs = any_uvs || part->HasTextureCoords(0);
    all_normals = all_normals && part->HasNormals();
  }
  SYMFM6D_CHECK(num_vertices > 0, path, ": mesh is empty (no vertices)");
  SYMFM6D_CHECK(num_triangles > 0, path, ": mesh has no faces (", num_vertices, " vertices)");

  Mesh mesh;
  mesh.vertices.resize(3, num_vertices);
  mesh.faces.resize(3, num_triangles);
  if (all_normals) mesh.normals.resize(3, num_vertices);
  if (any_uvs) mesh.uvs = Eigen::Matrix2Xd::Zero(2, num_vertices);
  long long v0 = 0, f0 = 0;
  int textured_material = -1;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* part = scene->mMeshes[m];
    for (unsigned i = 0; i < part->mNumVertices; ++i) {
      const aiVector3D& p = part->mVertices[i];
      mesh.vertices.col(v0 + i) = unit_scale * Eigen::Vector3d(p.x, p.y, p.z);
      if (all_normals) {
        const aiVector3D& n = part->mNormals[i];
        mesh.normals.col(v0 + i) = Eigen::Vector3d(n.x, n.y, n.z);
      }
      if (part->HasTextureCoords(0)) {
        const aiVector3D& t = part->mTextureCoords[0][i];
        mesh.uvs.col(v0 + i) = Eigen::Vector2d(t.x, t.y);
      }
    }
    for (unsigned f = 0; f < part->mNumFaces; ++f) {
      const aiFace& face = part->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) {
        SYMFM6D_CHECK(face.mIndices[k] < part->mNumVertices, path, ": face ", f, " of mesh ", m,
                      " uses vertex ", face.mIndices[k], " but the mesh has ", part->mNumVertices,
                      " vertices");
        mesh.faces(k, f0) = static_cast<int>(v0 + face.mIndices[k]);
      }
      ++f0;
    }
    v0 += part->mNumVertices;
    const aiMaterial* material = scene->mMaterials[part->mMaterialIndex];
    if (part->HasTextureCoords(0) && material->GetTextureCount(aiTextureType_DIFFUSE) > 0) {
      if (textured_material < 0) {
        textured_material = static_cast<int>(part->mMaterialIndex);
      } else if (textured_material != static_cast<int>(part->mMaterialIndex)) {
        SYMFM6D_LOG_WARNING("{}: several textured materials; only the first texture is used", path);
      }
    }
  }
  if (extension == ".ply") {
    const PlyHeader header = ParsePlyHeader(ReadWholeFile(path), path);
    SYMFM6D_CHECK(num_triangles >= header.num_faces, path, ": truncated PLY: the header declares ",
                  header.num_faces, " faces but only ", num_triangles, " were read");
  }
  if (textured_material >= 0) {
    aiString name;
    scene->mMaterials[textured_material]->GetTexture(aiTextureType_DIFFUSE, 0, &name);
    mesh.texture = LoadTexture(*scene, name, path);
  }
  if (all_normals) {
    // Renormalise; a zero normal from the file is replaced by the computed one below.
    bool bad = false;
    for (Eigen::Index i = 0; i < mesh.normals.cols(); ++i) {
      const double norm = mesh.normals.col(i).norm();
      if (!(norm > 1e-12) || !std::isfinite(norm)) {
        bad = true;
        break;
      }
      mesh.normals.col(i) /= norm;
    }
    if (bad) mesh.normals.resize(3, 0);
  }
  mesh.Check(path);
  if (!mesh.has_normals()) ComputeVertexNormals(mesh);
  return mesh;
}

void WriteMesh(const Mesh& mesh, const std::string& path, const MeshWriteOptions& options) {
  mesh.Check(path);
  SYMFM6D_CHECK(std::isfinite(options.file_units_per_metre) && options.file_units_per_metre > 0,
                path, ": file_units_per_metre must be positive");
  Eigen::Matrix3Xd normals;
  if (options.write_normals) {
    if (mesh.has_normals()) {
      normals = mesh.normals;
    } else {
      Mesh copy = mesh;
      ComputeVertexNormals(copy);
      normals = copy.normals;
    }
  }
  const std::string extension = Lower(fs::path(path).extension().string());
  SYMFM6D_CHECK(extension == ".ply" || extension == ".obj", path, ": unsupported mesh extension '",
                extension, "' (use .ply or .obj)");
  const fs::path folder = fs::path(path).parent_path();
  if (!folder.empty()) {
    std::error_code error;
    fs::create_directories(folder, error);
    SYMFM6D_CHECK(!error, path, ": cannot create folder ", folder.string(), " (", error.message(),
                  ")");
  }
  const std::string stem = Stem(path);
  std::string texture_file;
  if (mesh.has_texture()) {
    texture_file = stem + ".png";
    WriteImageAtomic((folder / texture_file).string(), mesh.texture);
  }
  if (extension == ".ply") {
    WriteFileAtomic(path, PlyText(mesh, normals, options.file_units_per_metre, texture_file));
    return;
  }
  std::string material_file;
  if (!texture_file.empty()) {
    material_file = stem + ".mtl";
    WriteFileAtomic((folder / material_file).string(),
                    "# Created by symfm6d\nnewmtl material_0\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\n"
                    "d 1\nillum 1\nmap_Kd " +
                        texture_file + "\n");
  }
  WriteFileAtomic(path, ObjText(mesh, normals, options.file_units_per_metre, material_file));
}

void WriteBopPly(const Mesh& mesh, const std::string& path) {
  SYMFM6D_CHECK(Lower(fs::path(path).extension().string()) == ".ply", path,
                ": a BOP model must be a .ply file");
  MeshWriteOptions options;
  options.file_units_per_metre = 1000.0;
  options.write_normals = true;
  WriteMesh(mesh, path, options);
}

}  // namespace symfm6d::mesh
