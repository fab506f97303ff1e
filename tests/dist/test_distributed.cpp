// Distributed rendering (dist/, docs/DISTRIBUTED.md) through the real binary under
// `mpirun --oversubscribe` on this machine: images bit-identical to one process for 1, 2 and 3 ranks
// (path tracer with the default light cache, BDPT, importance-bvh), the merged estimate equal to one
// process's, a mismatch between ranks reported by rank 0 in one line, a killed rank and a hung rank
// stopping the job with a message within a bounded time; checkpoints: kill -9, then --resume (alone or
// on several ranks) gives the uninterrupted image, and a checkpoint of another render is refused.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "film/image.h"
#include "support/test_support.h"

namespace candela {
namespace {

namespace fs = std::filesystem;
using test::RunResult;

// mpirun as root needs Open MPI's two confirmations; more ranks than cores need --oversubscribe
const std::string kMpirun =
    "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 timeout 120 mpirun --oversubscribe --bind-to none "
    "--mca btl_vader_single_copy_mechanism none";

RunResult mpirun(int ranks, const std::string& args, const fs::path& dir) {
  return test::run_command(kMpirun + " -n " + std::to_string(ranks) + " '" CANDELA_BINARY "' " + args, dir);
}

void expect_identical(const fs::path& a, const fs::path& b) {
  const Image x = read_image(a), y = read_image(b);
  ASSERT_EQ(x.width, y.width);
  ASSERT_EQ(x.height, y.height);
  size_t differ = 0;
  for (size_t i = 0; i < x.pixels.size(); ++i)
    for (int c = 0; c < 3; ++c) differ += x.pixels[i][c] != y.pixels[i][c];
  EXPECT_EQ(differ, 0u) << a << " against " << b;
}

const std::string kScene = "render builtin:default --resolution 64x48 --spp 6 --tile-size 16 --no-progress";

TEST(Distributed, ImagesAreBitIdenticalToOneProcess) {
  const fs::path dir = test::temp_dir("dist-images");
  for (const std::string integrator : {"path", "bdpt"}) {
    SCOPED_TRACE(integrator);
    const std::string args = kScene + " --integrator " + integrator + " --threads 1";
    RunResult single = test::run_candela(args + " -o one.exr", dir);
    ASSERT_EQ(single.code, 0) << single.err;
    for (int ranks : {1, 2, 3}) {
      const std::string out = integrator + std::to_string(ranks) + ".exr";
      RunResult r = mpirun(ranks, args + " -o " + out, dir);
      ASSERT_EQ(r.code, 0) << "ranks " << ranks << "\n" << r.err;
      expect_identical(dir / out, dir / "one.exr");
    }
  }
}

// IGI: a short walk (frames with the estimate, its light cache and the PDF carried from frame to frame)
// and a single refined IGI frame, on 1, 2 and 3 ranks, equal to one process's frames
TEST(Distributed, WalkAndIgiFramesAreBitIdenticalToOneProcess) {
  const fs::path dir = test::temp_dir("dist-walk");
  ASSERT_EQ(test::run_candela("generate building --preset small -o b.json", dir).code, 0);
  const std::string walk = "walk b.json --camera-path tour --frames 0:5 --resolution 64x48 --tile-size 16 --threads 1";
  const std::string igi = "render b.json --camera office --integrator igi --resolution 64x48 --spp 2 --tile-size 16 --threads 1";
  fs::create_directories(dir / "one");
  RunResult r = test::run_candela(walk + " -o one/%02d.exr", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_EQ(test::run_candela(igi + " -o igi.exr", dir).code, 0);
  for (int ranks : {1, 2, 3}) {
    SCOPED_TRACE(ranks);
    std::string sub = "r";
    sub += std::to_string(ranks);
    std::string igi_out = "igi";
    igi_out += sub + ".exr";
    fs::create_directories(dir / sub);
    r = mpirun(ranks, walk + " -o " + sub + "/%02d.exr", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    for (const char* f : {"00.exr", "02.exr", "04.exr"}) expect_identical(dir / sub / f, dir / "one" / f);
    r = mpirun(ranks, igi + " -o " + igi_out, dir);
    ASSERT_EQ(r.code, 0) << r.err;
    expect_identical(dir / igi_out, dir / "igi.exr");
  }
  // A time limit is rank 0's: every rank stops at the same frame (mpirun's own timeout: 120 s)
  r = mpirun(3, "render b.json --camera office --integrator igi --resolution 64x48 --spp 0 --time 1 --threads 1 -o timed.exr", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "timed.exr"));
}

TEST(Distributed, MergedEstimateEqualsOneProcess) {
  const fs::path dir = test::temp_dir("dist-estimate");
  const std::string args = kScene + " --light-sampler importance-bvh --estimate-ppp 2";
  ASSERT_EQ(test::run_candela(args + " -o one.exr --importance-out one.json", dir).code, 0);
  RunResult r = mpirun(3, args + " -o three.exr --importance-out three.json --threads 1", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string a = test::slurp(dir / "one.json"), b = test::slurp(dir / "three.json");
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b) << "the estimate merged from the workers' tiles differs";
  expect_identical(dir / "three.exr", dir / "one.exr");
}

TEST(Distributed, RanksThatDifferAreReportedInOneLine) {
  const fs::path dir = test::temp_dir("dist-mismatch");
  RunResult r = test::run_command(kMpirun + " -n 1 '" CANDELA_BINARY "' " + kScene + " -o a.exr : -n 1 '" CANDELA_BINARY "' " +
                                      kScene + " --seed 3 -o a.exr",
                                  dir);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("candela: the command line differs between rank 0"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "a.exr"));
}

// The pid of the candela process with MPI rank `rank` whose command line contains `marker`.
pid_t find_rank(int rank, const std::string& marker) {
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmdline = test::slurp(e.path() / "cmdline"), env = test::slurp(e.path() / "environ");
    for (char& c : cmdline) c = c == '\0' ? ' ' : c;
    if (cmdline.find("candela") == std::string::npos || cmdline.find(marker) == std::string::npos) continue;
    if (cmdline.find("mpirun") != std::string::npos || cmdline.find("timeout") == 0) continue;
    std::string want = "OMPI_COMM_WORLD_RANK=";
    want += std::to_string(rank);
    want.push_back('\0');
    if (env.find(want) != std::string::npos) return pid_t(std::stol(name));
  }
  return 0;
}

// Starts a long distributed render in the background (`extra` must ask for checkpoints), sends `sig` to
// rank `rank`'s process once the first pass is done, and waits (at most 60 s) for the job to end. Returns its result and how long it took after the act.
struct Stopped {
  RunResult result;
  double seconds_after = 0;
};
Stopped disturb_rank(const fs::path& dir, const std::string& marker, const std::string& extra, int rank, int sig) {
  const std::string cmd = kMpirun + " -n 3 '" CANDELA_BINARY "' render builtin:default --resolution 160x120 --spp 100000 "
                          "--threads 1 --no-progress -o " + marker + ".exr " + extra;
  const pid_t child = fork();
  if (child == 0) {
    RunResult r = test::run_command(cmd, dir);
    std::ofstream(dir / "code.txt") << r.code;
    std::ofstream(dir / "err.txt") << r.err;
    _exit(0);
  }
  pid_t target = 0;
  for (int i = 0; i < 200 && !target; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    target = find_rank(rank, marker);
  }
  Stopped s;
  if (!target) {
    kill(child, SIGKILL);
    ADD_FAILURE() << "rank " << rank << " never started";
    return s;
  }
  // Well into the passes: the first checkpoint is written after the first whole pass (a fixed delay
  // is not enough under the sanitizers, where start-up takes several times longer).
  for (int i = 0; i < 600 && !fs::exists(dir / "ck.bin"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  if (!fs::exists(dir / "ck.bin")) {
    kill(child, SIGKILL);
    ADD_FAILURE() << "no pass finished within 60 s";
    return s;
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const auto t0 = std::chrono::steady_clock::now();
  kill(target, sig);
  int status = 0;
  for (int i = 0; i < 600; ++i) {
    if (waitpid(child, &status, WNOHANG) == child) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  s.seconds_after = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (sig == SIGSTOP) kill(target, SIGKILL);
  const std::string code = test::slurp(dir / "code.txt");
  s.result.code = code.empty() ? -1 : std::stoi(code);
  s.result.err = test::slurp(dir / "err.txt");
  return s;
}

TEST(Distributed, KilledRankStopsTheJobWithAMessageAndKeepsTheCheckpoint) {
  const fs::path dir = test::temp_dir("dist-kill");
  Stopped s = disturb_rank(dir, "killtest", "--checkpoint ck.bin --checkpoint-every 0", 2, SIGKILL);
  EXPECT_LT(s.seconds_after, 30.0);
  EXPECT_NE(s.result.code, 0);
  EXPECT_NE(s.result.err.find("candela: the distributed render was stopped by mpirun"), std::string::npos) << s.result.err;
  EXPECT_TRUE(fs::exists(dir / "ck.bin"));
  EXPECT_FALSE(fs::exists(dir / "killtest.exr"));
}

TEST(Distributed, HungRankTimesOutWithAMessage) {
  const fs::path dir = test::temp_dir("dist-hang");
  Stopped s = disturb_rank(dir, "hangtest", "--mpi-timeout 2 --checkpoint ck.bin --checkpoint-every 0", 1, SIGSTOP);
  EXPECT_LT(s.seconds_after, 30.0);
  EXPECT_EQ(s.result.code, 3) << s.result.err;
  // Rank 0 names the hung rank: silent while holding tiles, or stopped half-way through a message
  EXPECT_NE(s.result.err.find("candela: rank"), std::string::npos) << s.result.err;
  EXPECT_NE(s.result.err.find("rank 1 (") , std::string::npos) << s.result.err;
  EXPECT_NE(s.result.err.find("stopping the distributed render"), std::string::npos) << s.result.err;
}

// kill -9 of a checkpointed render, then --resume: the image of the uninterrupted render with the same
// samples, resumed in one process and on three ranks.
TEST(Checkpoint, KilledRenderResumesToTheSameImage) {
  const fs::path dir = test::temp_dir("checkpoint-resume");
  for (const std::string integrator : {"path", "bdpt"}) {
    SCOPED_TRACE(integrator);
    const std::string args = "render builtin:default --resolution 96x72 --spp 200 --no-progress --integrator " + integrator;
    ASSERT_EQ(test::run_candela(args + " -o full.exr", dir).code, 0);
    fs::remove(dir / "ck.bin");
    const pid_t child = fork();
    if (child == 0) {
      test::run_candela(args + " -o never.exr --checkpoint ck.bin --checkpoint-every 0", dir);
      _exit(0);
    }
    // Kill the render (the candela process itself, not the shell) once a checkpoint exists
    for (int i = 0; i < 300 && !fs::exists(dir / "ck.bin"); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    ASSERT_TRUE(fs::exists(dir / "ck.bin"));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    test::run_command("pkill -9 -f 'never.exr --checkpoint ck.bin'", dir);
    waitpid(child, nullptr, 0);
    ASSERT_FALSE(fs::exists(dir / "never.exr")) << "the render finished before it was killed";
    RunResult r = test::run_candela(args + " -o resumed.exr --resume ck.bin", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("resumed at"), std::string::npos) << r.out;
    expect_identical(dir / "resumed.exr", dir / "full.exr");
    r = mpirun(3, args + " -o resumed3.exr --resume ck.bin --threads 1", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    expect_identical(dir / "resumed3.exr", dir / "full.exr");
  }
}

TEST(Checkpoint, ACheckpointOfAnotherRenderIsRefused) {
  const fs::path dir = test::temp_dir("checkpoint-other");
  const std::string args = "render builtin:default --resolution 32x24 --spp 4 --no-progress";
  ASSERT_EQ(test::run_candela(args + " -o a.exr --checkpoint ck.bin --checkpoint-every 0", dir).code, 0);
  RunResult r = test::run_candela(args + " --seed 5 -o b.exr --resume ck.bin", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("ck.bin: --resume: the checkpoint is of another render"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "b.exr"));
  std::ofstream(dir / "junk.bin") << "not a checkpoint";
  r = test::run_candela(args + " -o b.exr --resume junk.bin", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("junk.bin: --resume:"), std::string::npos) << r.err;
  r = test::run_candela(args + " -o b.exr --resume missing.bin", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("missing.bin: --resume: no such checkpoint file"), std::string::npos) << r.err;
  // A checkpoint that could not be written is found before rendering
  r = test::run_candela(args + " -o c.exr --checkpoint nowhere/ck.bin", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--checkpoint: nowhere/ck.bin: directory 'nowhere' does not exist"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "c.exr"));
}

}  // namespace
}  // namespace candela
