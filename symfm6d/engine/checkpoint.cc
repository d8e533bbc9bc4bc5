#include "symfm6d/engine/checkpoint.h"

#include "symfm6d/core/check.h"
#include "symfm6d/core/random.h"

#include <ATen/CPUGeneratorImpl.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>
#include <sstream>

#include <fcntl.h>
#include <unistd.h>

namespace symfm6d::engine {
namespace {

constexpr char kMagic[] = "SYMFM6D-CHECKPOINT-2\n";
// The trailer: "\n" + 20-digit payload length + " " + 16-hex-digit FNV-1a checksum + "\n".
constexpr size_t kTrailerSize = 1 + 20 + 1 + 16 + 1;

struct Fnv1a {
  uint64_t h = 0xcbf29ce484222325ull;
  void Add(const char* data, size_t size) {
    for (size_t i = 0; i < size; ++i)
      h = (h ^ static_cast<unsigned char>(data[i])) * 0x100000001b3ull;
  }
};

std::string Trailer(size_t length, uint64_t checksum) {
  char trailer[kTrailerSize + 1];
  std::snprintf(trailer, sizeof(trailer), "\n%020zu %016llx\n", length,
                static_cast<unsigned long long>(checksum));
  return std::string(trailer, kTrailerSize);
}

// Checks a framed file [magic][payload][trailer]; sets the payload's offset and size.
bool Verify(const std::string& bytes, size_t* offset, size_t* size, std::string* problem) {
  const size_t magic = std::strlen(kMagic);
  if (bytes.size() < magic || bytes.compare(0, magic, kMagic) != 0) {
    *problem = "not a symfm6d checkpoint (bad header)";
    return false;
  }
  if (bytes.size() < magic + kTrailerSize) {
    *problem = "truncated (" + std::to_string(bytes.size()) + " bytes)";
    return false;
  }
  const std::string trailer = bytes.substr(bytes.size() - kTrailerSize);
  const size_t length = std::strtoull(trailer.substr(1, 20).c_str(), nullptr, 10);
  if (trailer[0] != '\n' || trailer[21] != ' ' || length != bytes.size() - magic - kTrailerSize) {
    *problem = "truncated or damaged (no valid trailer)";
    return false;
  }
  Fnv1a hash;
  hash.Add(bytes.data() + magic, length);
  if (hash.h != std::strtoull(trailer.substr(22, 16).c_str(), nullptr, 16)) {
    *problem = "checksum mismatch (the file is damaged)";
    return false;
  }
  *offset = magic;
  *size = length;
  return true;
}

std::string ReadAll(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  SYMFM6D_CHECK(file.good(), path, ": cannot open checkpoint");
  return std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
}

// Streams the archive into path.tmp (hashing on the way), fsyncs, renames.
void WriteDurably(const std::string& path, torch::serialize::OutputArchive& archive) {
  const std::string temporary = path + ".tmp";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  SYMFM6D_CHECK(fd >= 0, path, ": cannot create ", temporary, " (", std::strerror(errno), ")");
  bool ok = true;
  std::string reason;
  size_t written = 0;
  auto write_all = [&](const char* data, size_t size) {
    while (ok && size > 0) {
      const ssize_t n = ::write(fd, data, size);
      if (n <= 0) {
        ok = false;
        reason = std::strerror(errno);
        return;
      }
      data += n;
      size -= static_cast<size_t>(n);
      written += static_cast<size_t>(n);
    }
  };
  write_all(kMagic, std::strlen(kMagic));
  Fnv1a hash;
  size_t payload = 0;
  try {
    archive.save_to([&](const void* data, size_t size) {
      hash.Add(static_cast<const char*>(data), size);
      payload += size;
      write_all(static_cast<const char*>(data), size);
      return ok ? size : 0;
    });
  } catch (const std::exception& e) {
    ok = false;
    if (reason.empty()) reason = e.what();
  }
  const std::string trailer = Trailer(payload, hash.h);
  write_all(trailer.data(), trailer.size());
  if (ok && ::fsync(fd) != 0) {
    ok = false;
    reason = std::strerror(errno);
  }
  ::close(fd);
  if (!ok) {
    std::remove(temporary.c_str());
    SYMFM6D_THROW(path, ": writing the checkpoint failed after ", written, " bytes (", reason,
                  "); the previous checkpoint is untouched");
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const std::string rename_reason = std::strerror(errno);
    std::remove(temporary.c_str());
    SYMFM6D_THROW(path, ": cannot rename ", temporary, " (", rename_reason, ")");
  }
}

}  // namespace

void CaptureRngState(TrainingState* state) {
  std::ostringstream stream;
  stream << core::GlobalRng();
  state->core_rng = stream.str();
  state->torch_rng = at::detail::getDefaultCPUGenerator().get_state();
}

void RestoreRngState(const TrainingState& state) {
  if (!state.core_rng.empty()) {
    std::istringstream stream(state.core_rng);
    stream >> core::GlobalRng();
    SYMFM6D_CHECK(!stream.fail(), "checkpoint: invalid core RNG state");
  }
  if (state.torch_rng.defined()) {
    at::Generator generator = at::detail::getDefaultCPUGenerator();  // Shares the default's state.
    std::lock_guard<std::mutex> lock(generator.mutex());
    generator.set_state(state.torch_rng);
  }
}

void SaveCheckpoint(const std::string& path,
                    const torch::nn::Module& model,
                    const torch::optim::Optimizer* optimizer,
                    const TrainingState& state) {
  torch::serialize::OutputArchive archive;
  torch::serialize::OutputArchive weights;
  for (const auto& p : model.named_parameters()) weights.write(p.key(), p.value().detach().cpu());
  for (const auto& b : model.named_buffers())
    weights.write(b.key(), b.value().cpu(), /*is_buffer=*/true);
  archive.write("model", weights);
  if (optimizer != nullptr) {
    torch::serialize::OutputArchive optimizer_archive;
    optimizer->save(optimizer_archive);
    archive.write("optimizer", optimizer_archive);
  }
  archive.write("epoch", state.epoch);
  archive.write("step", state.step);
  archive.write("data_position", state.data_position);
  archive.write("best_metric", state.best_metric);
  archive.write("architecture", state.architecture);
  archive.write("schedule", state.schedule);
  archive.write("core_rng", state.core_rng);
  archive.write("torch_rng",
                state.torch_rng.defined() ? state.torch_rng : torch::Tensor(torch::empty({0})));
  WriteDurably(path, archive);
}

bool IsValidCheckpoint(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file.good()) return false;
  const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  size_t offset = 0, size = 0;
  std::string problem;
  return Verify(bytes, &offset, &size, &problem);
}

void LoadCheckpoint(const std::string& path,
                    torch::nn::Module& model,
                    torch::optim::Optimizer* optimizer,
                    TrainingState* state,
                    const std::string& expected_architecture) {
  const std::string bytes = ReadAll(path);
  size_t offset = 0, size = 0;
  std::string problem;
  SYMFM6D_CHECK(Verify(bytes, &offset, &size, &problem), path, ": ", problem);
  torch::serialize::InputArchive archive;
  archive.load_from(bytes.data() + offset, size);
  c10::IValue value;
  archive.read("architecture", value);
  const std::string architecture = value.toStringRef();
  torch::serialize::InputArchive weights;
  archive.read("model", weights);
  // Check every tensor before copying any, so a mismatch leaves the model untouched and the
  // error lists all of them.
  std::vector<std::pair<torch::Tensor, torch::Tensor>> copies;  // (target, stored)
  std::vector<std::string> mismatches;
  auto check = [&](const std::string& name, const torch::Tensor& target, bool is_buffer) {
    torch::Tensor stored;
    if (!weights.try_read(name, stored, is_buffer)) {
      mismatches.push_back("missing: " + name);
    } else if (stored.sizes() != target.sizes()) {
      std::ostringstream line;
      line << "shape: " << name << " is " << stored.sizes() << " in the file, " << target.sizes()
           << " in the model";
      mismatches.push_back(line.str());
    } else {
      copies.emplace_back(target, stored);
    }
  };
  for (const auto& p : model.named_parameters()) check(p.key(), p.value(), false);
  for (const auto& b : model.named_buffers()) check(b.key(), b.value(), true);
  std::string listed;
  const size_t shown = std::min<size_t>(mismatches.size(), 12);
  for (size_t i = 0; i < shown; ++i) listed += "\n  " + mismatches[i];
  if (mismatches.size() > shown)
    listed += "\n  ... and " + std::to_string(mismatches.size() - shown) + " more";
  SYMFM6D_CHECK(expected_architecture.empty() || architecture == expected_architecture, path,
                ": checkpoint of another architecture (the file: ", architecture,
                "; the model: ", expected_architecture, ")",
                mismatches.empty()
                    ? std::string(" (every tensor has the same shape)")
                    : "; " + std::to_string(mismatches.size()) + " tensors do not fit:" + listed);
  SYMFM6D_CHECK(mismatches.empty(), path, ": the checkpoint does not fit the model (",
                mismatches.size(), " tensors):", listed);
  {
    torch::NoGradGuard no_grad;
    for (auto& [target, stored] : copies) target.copy_(stored);
  }
  if (optimizer != nullptr) {
    torch::serialize::InputArchive optimizer_archive;
    SYMFM6D_CHECK(archive.try_read("optimizer", optimizer_archive), path, ": no optimiser state");
    optimizer->load(optimizer_archive);
  }
  if (state != nullptr) {
    auto read_int = [&](const char* key) {
      archive.read(key, value);
      return value.toInt();
    };
    state->epoch = read_int("epoch");
    state->step = read_int("step");
    state->data_position = read_int("data_position");
    archive.read("best_metric", value);
    state->best_metric = value.toDouble();
    state->architecture = architecture;
    archive.read("schedule", value);
    state->schedule = value.toStringRef();
    archive.read("core_rng", value);
    state->core_rng = value.toStringRef();
    torch::Tensor rng;
    archive.read("torch_rng", rng);
    state->torch_rng = rng.numel() > 0 ? rng : torch::Tensor();
  }
}

}  // namespace symfm6d::engine
