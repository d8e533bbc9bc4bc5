// The distributed layer with real c10d groups: two ranks as two threads of this process, joined
// through a TCPStore on 127.0.0.1 and talking over Gloo, exactly as two processes would.
#include "symfm6d/distributed/process_group.h"

#include "symfm6d/core/check.h"
#include "symfm6d/distributed/gradient_sync.h"
#include "symfm6d/distributed/launch.h"
#include "symfm6d/models/sync_batch_norm.h"

#include <gtest/gtest.h>

#include <exception>
#include <map>
#include <thread>

#include "tests/testing/two_ranks.h"

namespace symfm6d::distributed {
namespace {

LaunchEnv Env(const std::map<std::string, std::string>& vars) {
  return ParseLaunchEnv([&](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  });
}

std::string ErrorOf(const std::map<std::string, std::string>& vars) {
  try {
    Env(vars);
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

TEST(LaunchEnv, ReadsTorchrunVariables) {
  const LaunchEnv none = Env({});
  EXPECT_FALSE(none.distributed);
  EXPECT_EQ(none.world_size, 1);
  const LaunchEnv env = Env({{"WORLD_SIZE", "4"},
                             {"RANK", "3"},
                             {"LOCAL_RANK", "1"},
                             {"LOCAL_WORLD_SIZE", "2"},
                             {"MASTER_ADDR", "node7"},
                             {"MASTER_PORT", "29511"},
                             {"TORCHELASTIC_USE_AGENT_STORE", "True"}});
  EXPECT_TRUE(env.distributed);
  EXPECT_EQ(env.world_size, 4);
  EXPECT_EQ(env.rank, 3);
  EXPECT_EQ(env.local_rank, 1);
  EXPECT_EQ(env.local_world_size, 2);
  EXPECT_EQ(env.master_addr, "node7");
  EXPECT_EQ(env.master_port, 29511);
  EXPECT_TRUE(env.agent_store);
  // LOCAL_RANK defaults to RANK on one machine.
  EXPECT_EQ(Env({{"WORLD_SIZE", "2"}, {"RANK", "1"}}).local_rank, 1);
}

TEST(LaunchEnv, BadValuesNameTheVariable) {
  EXPECT_NE(ErrorOf({{"WORLD_SIZE", "2"}, {"RANK", "2"}}).find("RANK=2 is outside 0..1"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"WORLD_SIZE", "two"}, {"RANK", "0"}}).find("WORLD_SIZE='two'"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"RANK", "0"}}).find("WORLD_SIZE is not"), std::string::npos);
  EXPECT_NE(ErrorOf({{"WORLD_SIZE", "2"}}).find("RANK is not"), std::string::npos);
  EXPECT_NE(ErrorOf({{"WORLD_SIZE", "2"}, {"RANK", "0"}, {"MASTER_PORT", "70000"}})
                .find("MASTER_PORT=70000"),
            std::string::npos);
}

// Runs body(rank, group) on two ranks (testing::OnTwoRanks), then a barrier.
void OnTwoRanks(const std::function<void(int, ProcessGroup&)>& body, double timeout_s = 30) {
  testing::OnTwoRanks(
      [&](std::shared_ptr<ProcessGroup> group) {
        body(group->rank(), *group);
        group->Barrier();
      },
      timeout_s);
}

TEST(ProcessGroup, AllReduceBroadcastAndStringsBetweenTwoRanks) {
  OnTwoRanks([](int rank, ProcessGroup& group) {
    EXPECT_EQ(group.world_size(), 2);
    EXPECT_EQ(group.backend(), "gloo");
    torch::Tensor t = torch::full({3}, static_cast<double>(rank + 1), torch::kDouble);
    group.AllReduce(t);
    EXPECT_TRUE(torch::equal(t, torch::full({3}, 3.0, torch::kDouble)));
    torch::Tensor m = torch::tensor({static_cast<float>(rank * 5)});
    group.AllReduce(m, /*max=*/true);
    EXPECT_EQ(m.item<float>(), 5.0f);
    // Several tensors of two dtypes from rank 1.
    torch::Tensor a = torch::full({2, 2}, static_cast<float>(rank));
    torch::Tensor b = torch::full({5}, static_cast<int64_t>(10 * rank), torch::kInt64);
    group.BroadcastAll({a, b}, /*root=*/1);
    EXPECT_TRUE(torch::equal(a, torch::ones({2, 2})));
    EXPECT_TRUE(torch::equal(b, torch::full({5}, int64_t{10}, torch::kInt64)));
    std::string text = rank == 0 ? std::string("from rank 0 \0 with a zero", 25) : "";
    group.BroadcastString(&text, 0);
    EXPECT_EQ(text, std::string("from rank 0 \0 with a zero", 25));
    // A second group works alongside the first.
    std::shared_ptr<ProcessGroup> other = group.NewGroup("other");
    torch::Tensor o = torch::ones({1});
    other->AllReduce(o);
    EXPECT_EQ(o.item<float>(), 2.0f);
  });
}

TEST(ProcessGroup, AFailedRankStopsTheOthersAtTheAgreement) {
  std::string message;
  try {
    OnTwoRanks([](int rank, ProcessGroup& group) {
      group.AgreeOrThrow(rank == 0, "to start");
      if (rank == 1) SYMFM6D_THROW("rank 1 could not read its data");  // Its own error.
    });
  } catch (const core::Error& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("1 other rank(s) failed to start"), std::string::npos) << message;
}

// A network small enough to compute by hand, with one parameter that gets no gradient.
struct Net : torch::nn::Module {
  Net() {
    a = register_module("a", torch::nn::Linear(6, 5));
    b = register_module("b", torch::nn::Linear(5, 3));
    unused = register_parameter("unused", torch::ones({4}));
  }
  torch::Tensor forward(const torch::Tensor& x) { return b->forward(torch::tanh(a->forward(x))); }
  torch::nn::Linear a{nullptr}, b{nullptr};
  torch::Tensor unused;
};

TEST(GradientSync, AveragesGradientsOverRanksInSeveralBuckets) {
  torch::manual_seed(3);
  const torch::Tensor inputs = torch::randn({2, 4, 6});  // Rank r's batch: inputs[r].
  // Reference: the mean of the two ranks' gradients, computed here in one place.
  Net reference;
  torch::manual_seed(1);
  for (auto& p : reference.parameters()) p.data().normal_();
  std::vector<torch::Tensor> expected;
  for (const torch::Tensor& p : reference.parameters()) expected.push_back(torch::zeros_like(p));
  for (int r = 0; r < 2; ++r) {
    reference.zero_grad();
    reference.forward(inputs[r]).pow(2).sum().backward();
    const auto params = reference.parameters();
    for (size_t i = 0; i < params.size(); ++i) {
      if (params[i].grad().defined()) expected[i] += params[i].grad() / 2;
    }
  }
  OnTwoRanks([&](int rank, ProcessGroup& group) {
    Net net;
    // Different initial values on rank 1: rank 0's are broadcast, as the trainer does. They are
    // copied, not drawn: the two ranks are threads that share torch's global generator.
    {
      torch::NoGradGuard no_grad;
      const auto source = reference.parameters();
      const auto params = net.parameters();
      for (size_t i = 0; i < params.size(); ++i) {
        params[i].copy_(rank == 0 ? source[i] : -3 * source[i] + 1);
      }
    }
    group.BroadcastAll(net.parameters(), 0);
    std::shared_ptr<ProcessGroup> grads = group.NewGroup("gradients");
    GradientSyncOptions options;
    options.bucket_mb = 100.0 / (1024 * 1024);  // 100 bytes: several buckets.
    GradientSync sync(net.parameters(), grads, options);
    EXPECT_GE(sync.num_buckets(), 3);
    for (int step = 0; step < 2; ++step) {  // The second step reuses the buckets.
      net.zero_grad();
      sync.Prepare();
      net.forward(inputs[rank]).pow(2).sum().backward();
      sync.Finish();
      const auto params = net.parameters();
      for (size_t i = 0; i < params.size(); ++i) {
        ASSERT_TRUE(params[i].grad().defined()) << i;
        EXPECT_TRUE(torch::allclose(params[i].grad(), expected[i], 1e-6, 1e-6))
            << "parameter " << i << " step " << step << "\n"
            << params[i].grad() << "\n"
            << expected[i];
      }
    }
    EXPECT_GT(sync.MeasureAllReduce(2), 0.0);
    EXPECT_EQ(ReplicaDifference(group, net.parameters()), 0.0);
  });
}

TEST(SyncBatchNorm, TwoHalvesOfABatchMatchOneBatchNormOverTheWholeBatch) {
  torch::manual_seed(5);
  const torch::Tensor x = torch::randn({4, 3, 5, 2}) * 2 + 1;
  const torch::Tensor w = torch::randn({4, 3, 5, 2});  // Loss = Σ w·y.
  // Reference: torch's batch norm on all four samples.
  models::SyncBatchNorm2d full(torch::nn::BatchNorm2dOptions(3).momentum(0.3));
  full->weight.data().uniform_(0.5, 1.5);
  full->bias.data().uniform_(-0.5, 0.5);
  const torch::Tensor x_full = x.clone().requires_grad_(true);
  const torch::Tensor y_full = full->forward(x_full);
  (y_full * w).sum().backward();
  OnTwoRanks([&](int rank, ProcessGroup& group) {
    models::SyncBatchNorm2d bn(torch::nn::BatchNorm2dOptions(3).momentum(0.3));
    {
      torch::NoGradGuard no_grad;
      bn->weight.copy_(full->weight);
      bn->bias.copy_(full->bias);
    }
    std::shared_ptr<ProcessGroup> stats = group.NewGroup("bn");
    EXPECT_EQ(models::EnableSyncBatchNorm(*bn, [stats](torch::Tensor& t) { stats->AllReduce(t); }),
              1);
    const torch::Tensor half = x.narrow(0, 2 * rank, 2).clone().requires_grad_(true);
    const torch::Tensor y = bn->forward(half);
    EXPECT_TRUE(torch::allclose(y, y_full.narrow(0, 2 * rank, 2), 1e-5, 1e-5));
    EXPECT_TRUE(torch::allclose(bn->running_mean, full->running_mean, 1e-6, 1e-6));
    EXPECT_TRUE(torch::allclose(bn->running_var, full->running_var, 1e-5, 1e-5));
    EXPECT_EQ(bn->num_batches_tracked.item<int64_t>(), 1);
    (y * w.narrow(0, 2 * rank, 2)).sum().backward();
    // The input gradient is the whole batch's (the statistics couple the halves) ...
    EXPECT_TRUE(torch::allclose(half.grad(), x_full.grad().narrow(0, 2 * rank, 2), 1e-5, 1e-5))
        << half.grad() << x_full.grad();
    // ... and the weight gradients add up to the whole batch's.
    torch::Tensor gw = bn->weight.grad().clone(), gb = bn->bias.grad().clone();
    group.AllReduce(gw);
    group.AllReduce(gb);
    EXPECT_TRUE(torch::allclose(gw, full->weight.grad(), 1e-5, 1e-5));
    EXPECT_TRUE(torch::allclose(gb, full->bias.grad(), 1e-5, 1e-5));
    // In eval mode it is torch's batch norm with the running statistics.
    bn->eval();
    const torch::Tensor expected_eval =
        torch::batch_norm(half.detach(), bn->weight, bn->bias, bn->running_mean, bn->running_var,
                          /*training=*/false, 0.0, bn->options.eps(), /*cudnn_enabled=*/false);
    EXPECT_TRUE(torch::allclose(bn->forward(half.detach()), expected_eval));
  });
}

}  // namespace
}  // namespace symfm6d::distributed
