// Distributed rendering (dist/, docs/DISTRIBUTED.md) through the real binary under
// `mpirun --oversubscribe` on this machine: images bit-identical to one process for 1, 2 and 3 ranks
// (path tracer with the default light cache, BDPT, importance-bvh) with the work split (every worker
// renders tiles, rank 0 too, and the camera rays summed over the ranks are W x H x spp, not a
// multiple), the merged estimate equal to one process's, a mismatch between ranks reported by rank 0
// in one line, a killed rank and a hung rank stopping the job with a message within a bounded time
// (and the killed job's checkpoint resumed); checkpoints: kill -9, then --resume (alone or on several
// ranks) renders only the passes after the checkpoint and gives the uninterrupted image; a checkpoint
// of another render, or a damaged one, is refused.
#include <gtest/gtest.h>

#include <map>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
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

// The work of a render of `ranks` processes (its --stats) was split: the camera rays summed over the
// ranks are one per pixel and sample (no rank rendered the image a second time), and with several
// ranks every rank rendered tiles, the server too on the threads serving leaves idle (none rendered alone).
void expect_split(const fs::path& stats, int ranks, uint64_t width, uint64_t height, uint64_t spp) {
  const nlohmann::json j = nlohmann::json::parse(test::slurp(stats));
  EXPECT_EQ(j["spp"].get<uint64_t>(), spp) << stats;
  EXPECT_EQ(j["rays"]["camera"].get<uint64_t>(), width * height * spp) << stats;
  EXPECT_EQ(j["samples"].get<uint64_t>(), width * height * spp) << stats;
  if (ranks == 1) {
    EXPECT_FALSE(j.contains("distributed")) << stats;
    return;
  }
  ASSERT_TRUE(j.contains("distributed")) << stats;
  EXPECT_EQ(j["distributed"]["processes"], ranks);
  const std::vector<uint64_t> tiles = j["distributed"]["tiles_by_rank"].get<std::vector<uint64_t>>();
  ASSERT_EQ(tiles.size(), size_t(ranks)) << stats;
  EXPECT_GT(tiles[0], 0u) << "the server renders tiles too";
  uint64_t total = 0;
  for (int r = 0; r < ranks; ++r) {
    if (r > 0) {
      EXPECT_GT(tiles[size_t(r)], 0u) << "rank " << r << " rendered nothing";
    }
    total += tiles[size_t(r)];
  }
  EXPECT_EQ(total, j["distributed"]["tiles"].get<uint64_t>());
}

TEST(Distributed, ImagesAreBitIdenticalToOneProcess) {
  const fs::path dir = test::temp_dir("dist-images");
  for (const std::string integrator : {"path", "bdpt"}) {
    SCOPED_TRACE(integrator);
    const std::string args = kScene + " --integrator " + integrator + " --threads 1";
    RunResult single = test::run_candela(args + " -o one.exr --stats one.json", dir);
    ASSERT_EQ(single.code, 0) << single.err;
    expect_split(dir / "one.json", 1, 64, 48, 6);
    const nlohmann::json one = nlohmann::json::parse(test::slurp(dir / "one.json"));
    for (int ranks : {1, 2, 3}) {
      const std::string out = integrator + std::to_string(ranks);
      RunResult r = mpirun(ranks, args + " -o " + out + ".exr --stats " + out + ".json", dir);
      ASSERT_EQ(r.code, 0) << "ranks " << ranks << "\n" << r.err;
      expect_identical(dir / (out + ".exr"), dir / "one.exr");
      expect_split(dir / (out + ".json"), ranks, 64, 48, 6);
      // Every ray kind, summed over the ranks, is what one process traces (the light cache's
      // learning pass included)
      const nlohmann::json j = nlohmann::json::parse(test::slurp(dir / (out + ".json")));
      EXPECT_EQ(j["rays"], one["rays"]) << "ranks " << ranks;
      EXPECT_EQ(j["estimate"]["rays"], one["estimate"]["rays"]) << "ranks " << ranks;
    }
  }
}

// IGI: a short walk (frames with the estimate, its light cache and the PDF carried from frame to frame)
// and a single refined IGI frame, on 1, 2 and 3 ranks, equal to one process's frames; the walk without
// the temporal reuse (workers filter their tiles and send final pixels), then on 3 ranks with it
// (walk's default: workers send G-buffer pixels, no apron), and on 2 ranks with --vpl-accept
TEST(Distributed, WalkAndIgiFramesAreBitIdenticalToOneProcess) {
  const fs::path dir = test::temp_dir("dist-walk");
  ASSERT_EQ(test::run_candela("generate building --preset small -o b.json", dir).code, 0);
  const std::string walk_reuse = "walk b.json --camera-path tour --frames 0:5 --resolution 64x48 --tile-size 16 --threads 1";
  const std::string walk = walk_reuse + " --reuse 0";
  const std::string igi = "render b.json --camera office --integrator igi --resolution 64x48 --spp 2 --tile-size 16 --threads 1";
  fs::create_directories(dir / "one");
  RunResult r = test::run_candela(walk + " -o one/%02d.exr", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  // The CSV: per frame, its cells by column name
  auto table = [](const fs::path& csv) {
    std::vector<std::map<std::string, std::string>> rows;
    std::istringstream in(test::slurp(csv));
    std::vector<std::string> names;
    for (std::string line; std::getline(in, line);) {
      std::vector<std::string> cells;
      std::istringstream cs(line);
      for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
      if (names.empty()) {
        names = cells;
        continue;
      }
      std::map<std::string, std::string> row;
      for (size_t i = 0; i < cells.size() && i < names.size(); ++i) row[names[i]] = cells[i];
      rows.push_back(row);
    }
    return rows;
  };
  // Without the times and the rays: the counts of every frame (VPLs, paths, lights, PDF change, ...)
  auto counts = [&](const fs::path& csv) {
    std::vector<std::string> rows;
    for (const auto& row : table(csv)) {
      std::string kept;
      for (const auto& [name, value] : row)
        if (!name.starts_with("ms_") && !name.ends_with("rays") && name != "apron_pixels") kept += name + "=" + value + ",";
      rows.push_back(kept);
    }
    return rows;
  };
  const std::vector<std::string> one_counts = counts(dir / "one" / "frames.csv");
  ASSERT_EQ(one_counts.size(), 5u);
  const auto one_table = table(dir / "one" / "frames.csv");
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
    EXPECT_EQ(counts(dir / sub / "frames.csv"), one_counts);
    // The camera rays of each frame summed over the ranks are one process's, plus (with more than one
    // rank, whose workers filter their own tiles) one for each pixel of the tiles' aprons: no rank
    // shaded a tile twice. 64 x 48 in tiles of 16, aprons of 1 pixel within the image: 568 pixels.
    const auto t = table(dir / sub / "frames.csv");
    ASSERT_EQ(t.size(), one_table.size());
    for (size_t f = 0; f < t.size(); ++f) {
      const uint64_t apron = ranks > 1 ? 568 : 0;
      EXPECT_EQ(std::stoull(t[f].at("apron_pixels")), apron) << "frame " << f;
      EXPECT_EQ(std::stoull(t[f].at("camera_rays")), std::stoull(one_table[f].at("camera_rays")) + apron) << "frame " << f;
      EXPECT_EQ(std::stoull(one_table[f].at("camera_rays")), 64u * 48u);
      EXPECT_EQ(t[f].at("estimate_rays"), one_table[f].at("estimate_rays")) << "the estimation paths, not more";
    }
    r = mpirun(ranks, igi + " -o " + igi_out, dir);
    ASSERT_EQ(r.code, 0) << r.err;
    expect_identical(dir / igi_out, dir / "igi.exr");
  }
  // With the reuse: the same frames as one process's, and no apron (the server filters)
  fs::create_directories(dir / "one-reuse");
  fs::create_directories(dir / "r3-reuse");
  ASSERT_EQ(test::run_candela(walk_reuse + " -o one-reuse/%02d.exr", dir).code, 0);
  r = mpirun(3, walk_reuse + " -o r3-reuse/%02d.exr", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"00.exr", "02.exr", "04.exr"}) expect_identical(dir / "r3-reuse" / f, dir / "one-reuse" / f);
  for (const auto& row : table(dir / "r3-reuse" / "frames.csv")) EXPECT_EQ(row.at("apron_pixels"), "0");
  // With --vpl-accept (VPLs kept by what they add to points of the view): every rank keeps the same
  fs::create_directories(dir / "one-accept");
  fs::create_directories(dir / "r2-accept");
  const std::string walk_accept = walk + " --vpl-accept 4";
  ASSERT_EQ(test::run_candela(walk_accept + " -o one-accept/%02d.exr", dir).code, 0);
  r = mpirun(2, walk_accept + " -o r2-accept/%02d.exr", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"00.exr", "02.exr", "04.exr"}) expect_identical(dir / "r2-accept" / f, dir / "one-accept" / f);
  EXPECT_EQ(counts(dir / "r2-accept" / "frames.csv"), counts(dir / "one-accept" / "frames.csv"));
  EXPECT_NE(counts(dir / "one-accept" / "frames.csv"), one_counts) << "--vpl-accept changed nothing";
  // A time limit is rank 0's: every rank stops at the same frame (mpirun's own timeout: 120 s)
  r = mpirun(3, "render b.json --camera office --integrator igi --resolution 64x48 --spp 0 --time 1 --threads 1 -o timed.exr", dir);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "timed.exr"));
}

TEST(Distributed, MergedEstimateEqualsOneProcess) {
  const fs::path dir = test::temp_dir("dist-estimate");
  const std::string args = kScene + " --light-sampler importance-bvh --estimate-ppp 2";
  ASSERT_EQ(test::run_candela(args + " -o one.exr --importance-out one.json", dir).code, 0);
  RunResult r = mpirun(3, args + " -o three.exr --importance-out three.json --threads 1 --stats s.json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  expect_split(dir / "s.json", 3, 64, 48, 6);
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
  // Well into the passes: a checkpoint is written after every whole pass; wait for the second one
  // (the file replaced by a rename: another inode), not for a delay, which is not enough under the
  // sanitizers, where start-up takes several times longer.
  auto inode = [&] {
    struct stat st {};
    return ::stat((dir / "ck.bin").c_str(), &st) == 0 ? st.st_ino : ino_t(0);
  };
  ino_t first = 0;
  if (!test::wait_until([&] { return (first = inode()) != 0; }, 60) ||
      !test::wait_until([&] { return inode() != first && inode() != 0; }, 60)) {
    kill(child, SIGKILL);
    ADD_FAILURE() << "no two passes finished within 120 s";
    return s;
  }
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

// A rank killed with -9: the job stops with a message, and its last checkpoint resumes, on three ranks
// again, to the image an uninterrupted render gives (only the passes after the checkpoint rendered).
TEST(Distributed, KilledRankStopsTheJobWithAMessageAndItsCheckpointResumes) {
  const fs::path dir = test::temp_dir("dist-kill");
  Stopped s = disturb_rank(dir, "killtest", "--checkpoint ck.bin --checkpoint-every 0", 2, SIGKILL);
  EXPECT_LT(s.seconds_after, 30.0);
  EXPECT_NE(s.result.code, 0);
  EXPECT_NE(s.result.err.find("candela: the distributed render was stopped by mpirun"), std::string::npos) << s.result.err;
  ASSERT_TRUE(fs::exists(dir / "ck.bin"));
  EXPECT_FALSE(fs::exists(dir / "killtest.exr"));

  // The same render (its key ignores --spp, -o, --stats and the checkpoint options), resumed: first to
  // fewer samples than it has (no pass, to learn how many it has), then 4 samples further
  const std::string args = "render builtin:default --resolution 160x120 --threads 1 --no-progress --resume ck.bin";
  RunResult r = mpirun(3, args + " --spp 1 -o at.exr --stats at.json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const uint64_t had = nlohmann::json::parse(test::slurp(dir / "at.json"))["resumed"]["spp"].get<uint64_t>();
  ASSERT_GE(had, 2u) << "the checkpoint was taken after the second pass at least";
  const std::string spp = std::to_string(had + 4);
  r = mpirun(3, args + " --spp " + spp + " -o resumed.exr --stats resumed.json", dir);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(test::slurp(dir / "resumed.json"));
  EXPECT_EQ(j["resumed"]["spp"].get<uint64_t>(), had);
  EXPECT_EQ(j["resumed"]["camera_rays_this_run"].get<uint64_t>(), 160u * 120u * 4u) << "only the passes after the checkpoint";
  expect_split(dir / "resumed.json", 3, 160, 120, had + 4);
  RunResult full = test::run_candela("render builtin:default --resolution 160x120 --no-progress --spp " + spp + " -o full.exr", dir);
  ASSERT_EQ(full.code, 0) << full.err;
  expect_identical(dir / "resumed.exr", dir / "full.exr");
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

// kill -9 of a checkpointed render once its first checkpoint exists (the event waited for), then
// --resume, in one process and on three ranks: only the passes after the checkpoint are rendered (the
// camera rays of the resumed run are W x H x the samples it added; rendering from pass 0 would trace
// them all again), and the image is the uninterrupted render's with the same samples.
TEST(Checkpoint, KilledRenderResumesToTheSameImage) {
  const fs::path dir = test::temp_dir("checkpoint-resume");
  const uint64_t W = 96, H = 72, spp = 64;
  for (const std::string integrator : {"path", "bdpt"}) {
    SCOPED_TRACE(integrator);
    const std::string args = "render builtin:default --resolution 96x72 --spp 64 --no-progress --integrator " + integrator;
    ASSERT_EQ(test::run_candela(args + " -o full.exr", dir).code, 0);
    fs::remove(dir / "ck.bin");
    const pid_t pid = test::spawn_candela("killed", {"render", "builtin:default", "--resolution", "96x72", "--spp", "64",
                                                     "--no-progress", "--integrator", integrator, "-o", "never.exr",
                                                     "--checkpoint", "ck.bin", "--checkpoint-every", "0"},
                                          dir);
    ASSERT_GT(pid, 0);
    const bool saved = test::wait_until([&] { return fs::exists(dir / "ck.bin"); }, 120, pid);
    kill(pid, SIGKILL);
    test::wait_exit(pid, 60);
    ASSERT_TRUE(saved) << test::slurp(dir / "killed.err");
    ASSERT_FALSE(fs::exists(dir / "never.exr")) << "the render finished before it was killed";
    RunResult r = test::run_candela(args + " -o resumed.exr --resume ck.bin --stats one.json", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("resumed at"), std::string::npos) << r.out;
    const nlohmann::json one = nlohmann::json::parse(test::slurp(dir / "one.json"));
    const uint64_t had = one["resumed"]["spp"].get<uint64_t>();
    EXPECT_GE(had, 1u);
    EXPECT_LT(had, spp);
    EXPECT_EQ(one["resumed"]["camera_rays_this_run"].get<uint64_t>(), W * H * (spp - had)) << "only the passes after it";
    EXPECT_EQ(one["rays"]["camera"].get<uint64_t>(), W * H * spp) << "the checkpoint's rays and this run's";
    expect_identical(dir / "resumed.exr", dir / "full.exr");
    r = mpirun(3, args + " -o resumed3.exr --resume ck.bin --threads 1 --stats three.json", dir);
    ASSERT_EQ(r.code, 0) << r.err;
    const nlohmann::json three = nlohmann::json::parse(test::slurp(dir / "three.json"));
    EXPECT_EQ(three["resumed"]["spp"].get<uint64_t>(), had);
    EXPECT_EQ(three["resumed"]["camera_rays_this_run"].get<uint64_t>(), W * H * (spp - had));
    expect_split(dir / "three.json", 3, W, H, spp);
    expect_identical(dir / "resumed3.exr", dir / "full.exr");
  }
}

// A checkpoint with flipped bytes (in its pixel sums, its sample counts, its counters) is refused in
// one line, never resumed into wrong pixels.
TEST(Checkpoint, ADamagedCheckpointIsRefused) {
  const fs::path dir = test::temp_dir("checkpoint-damaged");
  const std::string args = "render builtin:default --resolution 32x24 --spp 4 --no-progress";
  ASSERT_EQ(test::run_candela(args + " -o a.exr --checkpoint ck.bin --checkpoint-every 0", dir).code, 0);
  const std::string good = test::slurp(dir / "ck.bin");
  ASSERT_GT(good.size(), 32u * 24u * 8u);
  // The undamaged file resumes (so the refusals below are the damage's)
  RunResult ok = test::run_candela(args + " -o b.exr --resume ck.bin", dir);
  ASSERT_EQ(ok.code, 0) << ok.err;
  // Film pixels: sums, then counts, per pixel; the counters and the checksum at the end
  for (const size_t at : {good.size() / 2, good.size() / 2 + 12, good.size() - 40, good.size() - 2}) {
    SCOPED_TRACE(at);
    std::string bad = good;
    bad[at] = char(bad[at] ^ 0x10);
    std::ofstream(dir / "bad.bin", std::ios::binary) << bad;
    RunResult r = test::run_candela(args + " -o c.exr --resume bad.bin", dir);
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(test::line_count(r.err), 1u) << r.err;
    EXPECT_NE(r.err.find("bad.bin: --resume: the checkpoint is damaged (its checksum does not match)"), std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(dir / "c.exr"));
  }
  // Cut short
  std::ofstream(dir / "short.bin", std::ios::binary) << good.substr(0, good.size() / 3);
  RunResult r = test::run_candela(args + " -o c.exr --resume short.bin", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("short.bin: --resume: the checkpoint is damaged"), std::string::npos) << r.err;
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
  EXPECT_NE(r.err.find("missing.bin: cannot read the --resume checkpoint: no such file"), std::string::npos) << r.err;
  // A checkpoint that could not be written is found before rendering
  r = test::run_candela(args + " -o c.exr --checkpoint nowhere/ck.bin", dir);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--checkpoint: nowhere/ck.bin: directory 'nowhere' does not exist"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "c.exr"));
}

}  // namespace
}  // namespace candela
