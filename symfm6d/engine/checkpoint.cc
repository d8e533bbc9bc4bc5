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

constexpr char kMagic[] = "SYMFM6D-CHECKPOINT-1\n";

uint64_t Fnv1a(const std::string& bytes) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : bytes) h = (h ^ c) * 0x100000001b3ull;
  return h;
}

// [magic][16 hex checksum]\n[decimal length]\n[payload]
std::string Frame(const std::string& payload) {
  char header[64];
  std::snprintf(header, sizeof(header), "%016llx\n%zu\n",
                static_cast<unsigned long long>(Fnv1a(payload)), payload.size());
  return std::string(kMagic) + header + payload;
}

// The payload of a framed file, or an error message in *problem.
bool Unframe(const std::string& bytes, std::string* payload, std::string* problem) {
  const size_t magic = std::strlen(kMagic);
  if (bytes.size() < magic || bytes.compare(0, magic, kMagic) != 0) {
    *problem = "not a symfm6d checkpoint (bad header)";
    return false;
  }
  const size_t checksum_end = bytes.find('\n', magic);
  const size_t length_end =
      checksum_end == std::string::npos ? std::string::npos : bytes.find('\n', checksum_end + 1);
  if (length_end == std::string::npos) {
    *problem = "truncated header";
    return false;
  }
  const uint64_t checksum =
      std::strtoull(bytes.substr(magic, checksum_end - magic).c_str(), nullptr, 16);
  const size_t length = std::strtoull(
      bytes.substr(checksum_end + 1, length_end - checksum_end - 1).c_str(), nullptr, 10);
  if (bytes.size() - length_end - 1 != length) {
    *problem = "truncated: " + std::to_string(bytes.size() - length_end - 1) + " of " +
               std::to_string(length) + " payload bytes";
    return false;
  }
  *payload = bytes.substr(length_end + 1);
  if (Fnv1a(*payload) != checksum) {
    *problem = "checksum mismatch (the file is damaged)";
    return false;
  }
  return true;
}

std::string ReadAll(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  SYMFM6D_CHECK(file.good(), path, ": cannot open checkpoint");
  return std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
}

void WriteDurably(const std::string& path, const std::string& bytes) {
  const std::string temporary = path + ".tmp";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  SYMFM6D_CHECK(fd >= 0, path, ": cannot create ", temporary, " (", std::strerror(errno), ")");
  size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n <= 0) {
      const std::string reason = std::strerror(errno);
      ::close(fd);
      std::remove(temporary.c_str());
      SYMFM6D_THROW(path, ": writing the checkpoint failed after ", written, " of ", bytes.size(),
                    " bytes (", reason, "); the previous checkpoint is untouched");
    }
    written += static_cast<size_t>(n);
  }
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  if (!synced || !IsValidCheckpoint(temporary)) {
    std::remove(temporary.c_str());
    SYMFM6D_THROW(path,
                  ": the written checkpoint does not verify; the previous checkpoint is untouched");
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    const std::string reason = std::strerror(errno);
    std::remove(temporary.c_str());
    SYMFM6D_THROW(path, ": cannot rename ", temporary, " (", reason, ")");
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
  std::string payload;
  archive.save_to([&payload](const void* data, size_t size) {
    payload.append(static_cast<const char*>(data), size);
    return size;
  });
  WriteDurably(path, Frame(payload));
}

bool IsValidCheckpoint(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file.good()) return false;
  const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  std::string payload, problem;
  return Unframe(bytes, &payload, &problem);
}

void LoadCheckpoint(const std::string& path,
                    torch::nn::Module& model,
                    torch::optim::Optimizer* optimizer,
                    TrainingState* state,
                    const std::string& expected_architecture) {
  std::string payload, problem;
  SYMFM6D_CHECK(Unframe(ReadAll(path), &payload, &problem), path, ": ", problem);
  torch::serialize::InputArchive archive;
  archive.load_from(payload.data(), payload.size());
  c10::IValue value;
  archive.read("architecture", value);
  const std::string architecture = value.toStringRef();
  SYMFM6D_CHECK(expected_architecture.empty() || architecture == expected_architecture, path,
                ": checkpoint of another architecture:\n  file:     ", architecture,
                "\n  expected: ", expected_architecture);
  torch::serialize::InputArchive weights;
  archive.read("model", weights);
  std::string mismatches;
  torch::NoGradGuard no_grad;
  auto load = [&](const std::string& name, torch::Tensor& target, bool is_buffer) {
    torch::Tensor stored;
    if (!weights.try_read(name, stored, is_buffer)) {
      mismatches += "\n  missing: " + name;
      return;
    }
    if (stored.sizes() != target.sizes()) {
      std::ostringstream line;
      line << "\n  shape: " << name << " is " << stored.sizes() << " in the file, "
           << target.sizes() << " in the model";
      mismatches += line.str();
      return;
    }
    target.copy_(stored);
  };
  for (auto& p : model.named_parameters()) load(p.key(), p.value(), false);
  for (auto& b : model.named_buffers()) load(b.key(), b.value(), true);
  SYMFM6D_CHECK(mismatches.empty(), path, ": the checkpoint does not fit the model:", mismatches);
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
