#include "core/files.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <system_error>

#include "core/error.h"

namespace candela {

void write_file_atomic(const std::filesystem::path& path, std::string_view bytes) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path tmp =
      path.parent_path() / fmt::format(".{}.tmp-{}-{}", path.filename().string(), ::getpid(), counter++);
  auto fail = [&](int err, int fd) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    throw_user_error("{}: cannot write: {}", path.string(), std::generic_category().message(err));
  };
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) throw_user_error("{}: cannot write: {}", path.string(), std::generic_category().message(errno));

  // Write everything, retrying short writes and interrupts
  const char* p = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {
    ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(errno, fd);
    }
    p += n;
    left -= size_t(n);
  }

  // Make the data durable before the rename makes it visible
  if (::fsync(fd) != 0) fail(errno, fd);
  if (::close(fd) != 0) fail(errno, -1);
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail(errno, -1);
}

std::string read_regular_file(const std::filesystem::path& path, std::string_view what) {
  auto fail = [&](std::string_view reason) -> void {
    throw_user_error("{}: cannot read {}: {}", path.string(), what, reason);
  };
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) fail("no such file");
    fail(std::generic_category().message(errno));
  }
  if (!S_ISREG(st.st_mode)) fail("not a regular file");
  // O_NONBLOCK: should the name have become a FIFO since the stat, opening it must not wait
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) fail(std::generic_category().message(errno));
  std::string data;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    fail("not a regular file");
  }
  data.resize(size_t(st.st_size));
  size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::read(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      fail(std::generic_category().message(err));
    }
    if (n == 0) break;  // the file shrank while reading
    done += size_t(n);
  }
  ::close(fd);
  data.resize(done);
  return data;
}

}  // namespace candela
