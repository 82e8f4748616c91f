// Data-parallel training (training/distributed.h): the collectives; two processes against one
// process that takes the same two halves as micro-batches; a worker that dies; bad settings.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "render/util/error.h"
#include "tests/render/test_shell.h"
#include "tests/train/test_data.h"
#include "train/model/net.h"
#include "train/training/checkpoint.h"
#include "train/training/config.h"
#include "train/training/distributed.h"
#include "train/training/trainer.h"

namespace rdpn::train {
namespace {
namespace fs = std::filesystem;

int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof(address);
  ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address));
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length);
  ::close(fd);
  return ntohs(address.sin_port);
}

WorldOptions world(int rank, int size, int port) {
  WorldOptions w;
  w.rank = rank;
  w.world_size = size;
  w.local_rank = rank;
  w.master_port = port;
  w.timeout = std::chrono::seconds(20);
  return w;
}

/// Runs `body(parallel)` on ranks 0 and 1 of a world of two in two threads of this process.
template <typename Body>
void on_two_ranks(Body body) {
  const int port = free_port();
  std::array<std::string, 2> errors;
  std::vector<std::thread> threads;
  for (int rank = 0; rank < 2; ++rank) {
    threads.emplace_back([&, rank] {
      try {
        DataParallel parallel(world(rank, 2, port));
        body(parallel);
      } catch (const std::exception& e) {
        errors[rank] = e.what();
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(errors[0], "");
  EXPECT_EQ(errors[1], "");
}

TEST(DataParallel, AveragesAreTheSameBitsOnEveryRankAndDifferencesAreSeen) {
  std::array<std::vector<float>, 2> averaged;
  std::array<bool, 2> same{}, differ{}, grad_zero_filled{};
  on_two_ranks([&](DataParallel& parallel) {
    const int rank = parallel.world().rank;
    torch::Tensor a = torch::tensor({0.1f, 1e8f, -3.0f}) * (rank + 1);
    torch::Tensor b = torch::full({2, 2}, 1.0f / 3.0f + rank);
    parallel.average({a, b}, "test");
    averaged[rank] = {a[0].item<float>(), a[1].item<float>(), a[2].item<float>(),
                      b[1][1].item<float>()};
    same[rank] = parallel.same_on_every_rank(42, "test");
    differ[rank] = !parallel.same_on_every_rank(static_cast<uint64_t>(rank), "test");
    // A gradient only rank 1 has: rank 0 takes zeros, the mean is half rank 1's.
    torch::Tensor p = torch::zeros({3}, torch::requires_grad());
    torch::Tensor unused = torch::zeros({2}, torch::requires_grad());
    if (rank == 1) p.mutable_grad() = torch::full({3}, 4.0f);
    parallel.average_gradients({p, unused});
    grad_zero_filled[rank] =
        p.grad().defined() && p.grad()[0].item<float>() == 2.0f && !unused.grad().defined();
  });
  EXPECT_EQ(averaged[0], averaged[1]) << "bitwise the same on both ranks";
  EXPECT_FLOAT_EQ(averaged[0][0], 0.15f);
  EXPECT_FLOAT_EQ(averaged[0][1], 1.5e8f);
  EXPECT_FLOAT_EQ(averaged[0][3], 1.0f / 3.0f + 0.5f);
  EXPECT_TRUE(same[0] && same[1]);
  EXPECT_TRUE(differ[0] && differ[1]);
  EXPECT_TRUE(grad_zero_filled[0] && grad_zero_filled[1]);
}

using Outcome = rdpn::test::ShellOutcome;

Outcome shell(const std::string& command) {
  return rdpn::test::run_shell(command);
}

/// The tiny configuration written to DIR/tiny.yaml (run folder DIR/run), `steps` updates.
fs::path write_config(const fs::path& dir, int64_t steps, int batch = 4) {
  TrainConfig config = test::tiny_config(dir / "run");
  config.run.steps = steps;
  config.run.batch_size = batch;
  config.run.checkpoint_every = 1000;
  std::ofstream(dir / "tiny.yaml") << config_to_yaml(config);
  return dir / "tiny.yaml";
}

std::vector<torch::Tensor> checkpoint_parameters(const fs::path& file, const NetOptions& model) {
  RdpnNet net(model);
  load_checkpoint(file, net, nullptr);
  std::vector<torch::Tensor> out;
  for (const torch::Tensor& p : net->parameters()) out.push_back(p.detach().clone());
  return out;
}

TEST(DataParallel, TwoProcessesTrainAsOneProcessWithTheTwoHalvesAsMicroBatches) {
  const fs::path dir = test::fresh_dir();
  const fs::path config_file = write_config(dir, 8);
  // Two workers; the trainer compares the ranks' parameter checksums after every update
  // (log_every 1) and stops with an error if they differ at all.
  const Outcome two = shell(std::string(RDPN_TRAIN_BINARY) + " fit --config " +
                            config_file.string() + " --nproc 2 --out " + (dir / "two").string());
  ASSERT_EQ(two.exit_code, 0) << two.output;
  EXPECT_NE(two.output.find("(2 processes)"), std::string::npos) << two.output;
  // One process, the same global batch of 4 in two micro-batches of 2: the same two halves.
  TrainConfig one = parse_config(
      std::string(std::istreambuf_iterator<char>(*std::make_unique<std::ifstream>(config_file)),
                  std::istreambuf_iterator<char>()),
      "tiny.yaml");
  one.run.out = (dir / "one").string();
  one.run.micro_batches = 2;
  FitOptions options;
  options.progress = false;
  fit(one, options);

  const auto a = checkpoint_parameters(dir / "two" / "checkpoint.pt", one.model);
  const auto b = checkpoint_parameters(dir / "one" / "checkpoint.pt", one.model);
  ASSERT_EQ(a.size(), b.size());
  double worst = 0, moved = 0;
  const auto initial = [&] {
    torch::manual_seed(one.run.seed);
    RdpnNet fresh(one.model);
    std::vector<torch::Tensor> out;
    for (const torch::Tensor& p : fresh->parameters()) out.push_back(p.detach().clone());
    return out;
  }();
  for (size_t i = 0; i < a.size(); ++i) {
    worst = std::max(worst, (a[i] - b[i]).abs().max().item<double>());
    moved = std::max(moved, (a[i] - initial[i]).abs().max().item<double>());
  }
  std::printf(
      "two processes vs one with two micro-batches: max |parameter difference| %.3g "
      "after 8 steps (largest change from the start %.3g)\n",
      worst, moved);
  EXPECT_LE(worst, 1e-6);
  EXPECT_GT(moved, 1e-3) << "the parameters moved: the comparison means something";
  // Rank 0 alone wrote the run folder.
  EXPECT_TRUE(fs::exists(dir / "two" / "log.csv"));
  EXPECT_TRUE(fs::exists(dir / "two" / "config.yaml"));

  // --resume continues only with the world size that wrote the checkpoint.
  const Outcome resumed =
      shell(std::string(RDPN_TRAIN_BINARY) + " fit --config " + config_file.string() +
            " --resume --set train.steps=9 --out " + (dir / "two").string());
  EXPECT_EQ(resumed.exit_code, 2) << resumed.output;
  EXPECT_NE(resumed.output.find("world_size"), std::string::npos) << resumed.output;
}

TEST(DataParallel, AWorkerThatDiesStopsTheOthersWithAClearError) {
  const fs::path dir = test::fresh_dir();
  const fs::path config_file = write_config(dir, 100000);
  const std::string port = std::to_string(free_port());
  std::array<pid_t, 2> pids{};
  for (int rank = 0; rank < 2; ++rank) {
    pids[rank] = ::fork();
    ASSERT_GE(pids[rank], 0);
    if (pids[rank] == 0) {
      ::setenv("RANK", std::to_string(rank).c_str(), 1);
      ::setenv("WORLD_SIZE", "2", 1);
      ::setenv("MASTER_ADDR", "127.0.0.1", 1);
      ::setenv("MASTER_PORT", port.c_str(), 1);
      ::setenv("RDPN_DIST_TIMEOUT_S", "10", 1);
      const std::string log = (dir / ("rank" + std::to_string(rank) + ".txt")).string();
      const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      const std::string binary = RDPN_TRAIN_BINARY, file = config_file.string();
      ::execl(binary.c_str(), binary.c_str(), "fit", "--config", file.c_str(),
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  // Once training runs (rank 0 has written config.yaml and the first log lines pass), kill 1.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(dir / "run" / "config.yaml") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  ::kill(pids[1], SIGKILL);
  const auto killed_at = std::chrono::steady_clock::now();
  int status = 0;
  ::waitpid(pids[1], &status, 0);
  // Rank 0 must stop by itself, with an error, within the timeout (plus start-up slack).
  bool exited = false;
  while (std::chrono::steady_clock::now() - killed_at < std::chrono::seconds(40)) {
    if (::waitpid(pids[0], &status, WNOHANG) == pids[0]) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (!exited) {
    ::kill(pids[0], SIGKILL);
    ::waitpid(pids[0], &status, 0);
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
  std::ifstream in(dir / "rank0.txt");
  const std::string output((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_TRUE(exited) << "rank 0 hung after rank 1 died: " << output;
  std::printf("rank 0 stopped %.1f s after rank 1 was killed\n", seconds);
  EXPECT_NE(WEXITSTATUS(status), 0);
  EXPECT_NE(output.find("rank 0 of 2"), std::string::npos) << output;
  EXPECT_NE(output.find("failed"), std::string::npos) << output;
}

TEST(DataParallel, BadSettingsAreClearErrorsNamingTheVariableOrKey) {
  const fs::path dir = test::fresh_dir();
  const fs::path config_file = write_config(dir, 2);
  const std::string fit = std::string(RDPN_TRAIN_BINARY) + " fit --config " + config_file.string();
  struct Case {
    std::string environment, expected;
  };
  const std::vector<Case> cases = {
      {"WORLD_SIZE=0", "WORLD_SIZE"},
      {"WORLD_SIZE=2 RANK=2", "RANK"},
      {"WORLD_SIZE=2", "RANK"},
      {"WORLD_SIZE=2 RANK=0 MASTER_PORT=99999", "MASTER_PORT"},
      // Rank 1 alone: nobody serves the store at MASTER_ADDR:MASTER_PORT.
      {"WORLD_SIZE=2 RANK=1 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + std::to_string(free_port()) +
           " RDPN_DIST_TIMEOUT_S=3",
       "rendezvous"},
  };
  for (const Case& c : cases) {
    const Outcome outcome = shell("env " + c.environment + " " + fit);
    EXPECT_NE(outcome.exit_code, 0) << c.environment;
    EXPECT_NE(outcome.output.find(c.expected), std::string::npos)
        << c.environment << ": " << outcome.output;
  }
  // A global batch of 4 does not split over 3 processes.
  const Outcome odd = shell(fit + " --nproc 3");
  EXPECT_NE(odd.exit_code, 0);
  EXPECT_NE(odd.output.find("train.batch_size"), std::string::npos) << odd.output;
  EXPECT_FALSE(fs::exists(dir / "run" / "checkpoint.pt"));
}

}  // namespace
}  // namespace rdpn::train
