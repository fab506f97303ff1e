// Helpers shared by the test suites: paths to ../shared and the built binary, temporary directories.
#pragma once

#include <filesystem>
#include <functional>
#include <initializer_list>
#include <sys/types.h>
#include <string>
#include <vector>

namespace candela::test {

// ../shared/scenes/<relative>
std::filesystem::path shared_scene(const std::string& relative);
// A fresh empty directory under the system temp dir, unique per call.
std::filesystem::path temp_dir(const std::string& tag);

// The whole content of a file ("" when it cannot be read).
std::string slurp(const std::filesystem::path& p);
// Names of the entries of dir, sorted.
std::vector<std::string> files_in(const std::filesystem::path& dir);

// Runs f, which must throw a one-line UserError containing every string of `parts` (a gtest failure
// otherwise).
void expect_user_error(const std::function<void()>& f, std::initializer_list<std::string> parts);

// Lines in s (a last line without a newline counts).
size_t line_count(const std::string& s);

// Runs the candela binary with `args` (shell words) in directory `dir`, stdin from /dev/null.
struct RunResult {
  int code = -1;  // exit code, -1 when killed by a signal
  std::string out, err;
};
RunResult run_candela(const std::string& args, const std::filesystem::path& dir);
// Runs a shell command line in `dir` (stdin from /dev/null), capturing stdout and stderr.
RunResult run_command(const std::string& command, const std::filesystem::path& dir);

// Starts `program` with `args` (no shell) in `dir`, stdin from /dev/null, stdout and stderr into
// dir/<name>.out and dir/<name>.err, in a process group of its own (as a shell starts a job, so that
// kill(-pid, sig) is what Ctrl-C at a terminal does). Returns its pid.
pid_t spawn(const std::string& name, const std::string& program, const std::vector<std::string>& args,
            const std::filesystem::path& dir);
pid_t spawn_candela(const std::string& name, const std::vector<std::string>& args, const std::filesystem::path& dir);
// Waits for `pid` to end, at most `seconds`: its exit code (0-255), 256 + the signal that ended it
// (so that a process killed by SIGTERM is not taken for one that exited with 143), or -1 when it
// still runs (it is then killed).
int wait_exit(pid_t pid, double seconds);
// Waits until `ready()` holds, polling every 10 ms, at most `seconds`; false when it never did or when
// process `pid` (if not 0) ended first. For waiting on an event (a file, a pass) instead of a timer.
bool wait_until(const std::function<bool()>& ready, double seconds, pid_t pid = 0);

}  // namespace candela::test
