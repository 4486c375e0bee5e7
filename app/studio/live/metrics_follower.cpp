#include "live/metrics_follower.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "mrta/sim/files.h"

namespace mrta::studio {

MetricsFollower::MetricsFollower(std::string path) : m_path(std::move(path)) {}

MetricsFollower::Update MetricsFollower::Poll() {
  Update update;
  const int fd = ::open(m_path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    update.error = m_path + ": " + std::strerror(errno);
    return update;
  }
  struct stat st;
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    update.error = m_path + ": not a regular file";
    ::close(fd);
    return update;
  }
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  const bool replaced = !m_open || m_device != static_cast<uint64_t>(st.st_dev) || m_inode != static_cast<uint64_t>(st.st_ino);
  if (replaced || size < m_offset) {
    update.restarted = true;
    m_open = true;
    m_device = static_cast<uint64_t>(st.st_dev);
    m_inode = static_cast<uint64_t>(st.st_ino);
    m_offset = 0;
    m_partial.clear();
  }
  m_modifiedAt = static_cast<double>(st.st_mtim.tv_sec) + st.st_mtim.tv_nsec * 1e-9;
  if (size > sim::kMaxDataFileBytes) {
    update.error = m_path + ": larger than " + std::to_string(sim::kMaxDataFileBytes >> 20) + " MiB; not a metrics log";
    ::close(fd);
    return update;
  }
  std::string added(size - m_offset, '\0');
  size_t got = 0;
  while (got < added.size()) {
    const ssize_t n = ::pread(fd, &added[got], added.size() - got, static_cast<off_t>(m_offset + got));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // the file was cut meanwhile: the next Poll sees it
    got += static_cast<size_t>(n);
  }
  ::close(fd);
  added.resize(got);
  m_offset += got;
  m_partial += added;
  size_t start = 0;
  for (size_t nl; (nl = m_partial.find('\n', start)) != std::string::npos; start = nl + 1) {
    if (nl > start) update.lines.push_back(m_partial.substr(start, nl - start));
  }
  m_partial.erase(0, start);
  return update;
}

}  // namespace mrta::studio
