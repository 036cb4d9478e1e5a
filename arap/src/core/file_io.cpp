// Whole-file reads that refuse what is not a regular file, and all-or-nothing writes through
// temporary files, with a small registry of the temporaries so that a signal can remove them.
#include "arap/file_io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <system_error>

namespace arap {
namespace {

std::string systemReason(int error = errno) {
  return std::strerror(error);
}

std::string kindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a named pipe (FIFO)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symbolic link";
  return "something";
}

std::string sizeText(std::uintmax_t bytes) {
  if (bytes >= (std::uintmax_t{1} << 30) && bytes % (std::uintmax_t{1} << 30) == 0)
    return std::to_string(bytes >> 30) + " GiB";
  if (bytes >= (std::uintmax_t{1} << 20) && bytes % (std::uintmax_t{1} << 20) == 0)
    return std::to_string(bytes >> 20) + " MiB";
  return std::to_string(bytes) + " bytes";
}

// The temporaries of writes in progress, for the signal handler. A slot is claimed with a
// compare-and-swap and published (state 2) only once its path is complete, so the handler reads
// only whole paths; lock-free atomics and unlink are safe in a handler.
constexpr int kSlots = 16;
constexpr std::size_t kSlotPath = 4096;
struct TempSlot {
  std::atomic<int> state{0};  // 0 free, 1 being filled, 2 holds a path
  char path[kSlotPath];
};
TempSlot gSlots[kSlots];
static_assert(std::atomic<int>::is_always_lock_free);

int registerTemporary(const std::string& path) {
  if (path.size() >= kSlotPath) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (!gSlots[i].state.compare_exchange_strong(expected, 1)) continue;
    std::memcpy(gSlots[i].path, path.c_str(), path.size() + 1);
    gSlots[i].state.store(2);
    return i;
  }
  return -1;  // more writes at once than slots: this one is simply not cleaned up on a signal
}

void unregisterTemporary(int slot) {
  if (slot >= 0) gSlots[slot].state.store(0);
}

extern "C" void removeTemporariesAndDie(int signal) {
  const int savedErrno = errno;
  for (TempSlot& slot : gSlots)
    if (slot.state.load() == 2) ::unlink(slot.path);
  errno = savedErrno;
  std::signal(signal, SIG_DFL);
  std::raise(signal);  // delivered once this handler returns: the process ends as it would have
}

bool writeAll(int fd, std::string_view contents) {
  while (!contents.empty()) {
    const ssize_t put = ::write(fd, contents.data(), contents.size());
    if (put < 0 && errno == EINTR) continue;
    if (put < 0) return false;
    if (put == 0) {
      errno = EIO;
      return false;
    }
    contents.remove_prefix(static_cast<std::size_t>(put));
  }
  return true;
}

// Where a write to `path` must go: the path itself, or the regular file a link points at.
Result<std::filesystem::path> resolveDestination(const std::filesystem::path& path) {
  const std::string file = path.string();
  if (!path.has_filename()) return makeError(file + ": not a file name");
  struct stat info {};
  if (::lstat(path.c_str(), &info) != 0) {
    if (errno == ENOENT) return path;  // a new file (a missing folder fails when it is created)
    return makeError(file + ": cannot write (" + systemReason() + ")");
  }
  if (S_ISREG(info.st_mode)) return path;
  if (S_ISLNK(info.st_mode)) {
    struct stat target {};
    if (::stat(path.c_str(), &target) != 0)
      return makeError(file + ": a link to nothing, not replaced");
    if (!S_ISREG(target.st_mode))
      return makeError(file + ": a link to " + kindOf(target.st_mode) + ", not replaced");
    std::error_code ec;
    std::filesystem::path resolved = std::filesystem::canonical(path, ec);
    if (ec) return makeError(file + ": cannot write (" + ec.message() + ")");
    return resolved;
  }
  return makeError(file + ": " + kindOf(info.st_mode) + ", not a regular file; not replaced");
}

// One file written to its temporary; removed again unless committed.
struct Staged {
  std::filesystem::path temp;
  std::filesystem::path destination;
  int slot = -1;
};

class Staging {
 public:
  Staging() = default;
  Staging(const Staging&) = delete;
  Staging& operator=(const Staging&) = delete;
  ~Staging() {
    for (Staged& s : staged_) {
      if (!s.temp.empty()) ::unlink(s.temp.c_str());
      unregisterTemporary(s.slot);
    }
  }

  Result<void> stage(const std::filesystem::path& destination, const std::string& file,
                     std::string_view contents) {
    // The temporary sits beside the destination because rename is atomic only within one file
    // system; the leading dot keeps it out of casual listings while it exists.
    static std::atomic<unsigned> counter{0};
    const std::filesystem::path folder =
        destination.has_parent_path() ? destination.parent_path() : ".";
    Staged s;
    s.destination = destination;
    int fd = -1;
    for (int attempt = 0; attempt < 100 && fd < 0; ++attempt) {
      std::string name = destination.filename().string();
      name.insert(0, 1, '.');
      name.append(".tmp-").append(std::to_string(::getpid())).append("-");
      name.append(std::to_string(counter++));
      s.temp = folder / name;
      // Registered before it exists: a signal right after the open must find it. (A name that
      // turns out taken holds our pid, so it is a leftover of a dead process and may go too.)
      s.slot = registerTemporary(s.temp.string());
      fd = ::open(s.temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
      if (fd < 0) {
        const int error = errno;
        unregisterTemporary(s.slot);
        s.slot = -1;
        if (error != EEXIST)
          return makeError(file + ": cannot write (" + systemReason(error) + ")");
      }
    }
    if (fd < 0) return makeError(file + ": cannot create a temporary file beside it");
    staged_.push_back(s);

    // fsync before rename: otherwise a crash can leave the new name pointing at empty data.
    bool ok = writeAll(fd, contents) && ::fsync(fd) == 0;
    int error = ok ? 0 : errno;
    if (::close(fd) != 0 && ok) {
      ok = false;
      error = errno;
    }
    if (!ok) return makeError(file + ": cannot write (" + systemReason(error) + ")");
    return {};
  }

  Result<void> commit(const std::vector<std::string>& names) {
    for (std::size_t i = 0; i < staged_.size(); ++i) {
      Staged& s = staged_[i];
      if (::rename(s.temp.c_str(), s.destination.c_str()) != 0)
        return makeError(names[i] + ": cannot write (" + systemReason() + ")");
      s.temp.clear();
      unregisterTemporary(s.slot);
      s.slot = -1;
    }
    return {};
  }

 private:
  std::vector<Staged> staged_;
};

}  // namespace

Result<std::string> readRegularFile(const std::filesystem::path& path, std::uintmax_t maxBytes) {
  const std::string file = path.string();
  // stat before open: opening a FIFO for reading blocks until a writer comes.
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0)
    return makeError(file + ": cannot open (" + systemReason() + ")");
  if (!S_ISREG(info.st_mode))
    return makeError(file + ": " + kindOf(info.st_mode) + ", not a regular file");
  // O_NONBLOCK in case the path was swapped for a FIFO since the stat; it does nothing to a
  // regular file.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK | O_NOCTTY);
  if (fd < 0) return makeError(file + ": cannot open (" + systemReason() + ")");
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd);
    return makeError(file + ": not a regular file");
  }
  const auto size = static_cast<std::uintmax_t>(info.st_size);
  if (size > maxBytes) {
    ::close(fd);
    return makeError(file + ": " + sizeText(size) + ", larger than the " + sizeText(maxBytes) +
                     " read at most");
  }
  std::string bytes(static_cast<std::size_t>(size), '\0');
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t got = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) {
      const std::string reason = systemReason();
      ::close(fd);
      return makeError(file + ": cannot read (" + reason + ")");
    }
    if (got == 0) break;  // the file shrank while being read
    done += static_cast<std::size_t>(got);
  }
  ::close(fd);
  bytes.resize(done);
  return bytes;
}

Result<void> checkDestination(const std::filesystem::path& path) {
  Result<std::filesystem::path> resolved = resolveDestination(path);
  if (!resolved) return resolved.error();
  return {};
}

namespace {

Result<void> writeAllOrNothing(const std::vector<std::filesystem::path>& paths,
                               const std::vector<std::string_view>& contents) {
  std::vector<std::filesystem::path> destinations;
  std::vector<std::filesystem::path> identities;  // for spotting one file named twice
  std::vector<std::string> names;
  for (const std::filesystem::path& path : paths) {
    Result<std::filesystem::path> resolved = resolveDestination(path);
    if (!resolved) return resolved.error();
    std::error_code ec;
    std::filesystem::path identity = std::filesystem::weakly_canonical(*resolved, ec);
    if (ec) identity = std::filesystem::absolute(*resolved, ec).lexically_normal();
    for (std::size_t i = 0; i < identities.size(); ++i)
      if (identities[i] == identity)
        return makeError(path.string() + ": named twice as an output (" + names[i] + " and " +
                         path.string() + " are the same file)");
    destinations.push_back(*resolved);
    identities.push_back(std::move(identity));
    names.push_back(path.string());
  }
  Staging staging;
  for (std::size_t i = 0; i < paths.size(); ++i)
    if (Result<void> staged = staging.stage(destinations[i], names[i], contents[i]); !staged)
      return staged;
  return staging.commit(names);
}

}  // namespace

Result<void> writeFilesAtomically(const std::vector<OutputFile>& files) {
  std::vector<std::filesystem::path> paths;
  std::vector<std::string_view> contents;
  for (const OutputFile& f : files) {
    paths.push_back(f.path);
    contents.push_back(f.contents);
  }
  return writeAllOrNothing(paths, contents);
}

Result<void> writeFileAtomically(const std::filesystem::path& path, std::string_view contents) {
  return writeAllOrNothing({path}, {contents});
}

void removeTemporaryFilesOnSignals() {
  for (int signal : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction action {};
    if (::sigaction(signal, nullptr, &action) != 0) continue;
    // A signal the parent chose to ignore (nohup, a background job) stays ignored.
    if (action.sa_handler == SIG_IGN) continue;
    struct sigaction handler {};
    handler.sa_handler = removeTemporariesAndDie;
    sigemptyset(&handler.sa_mask);
    ::sigaction(signal, &handler, nullptr);
  }
  // Past a file-size limit (ulimit -f) the default is to die of SIGXFSZ with the temporary left
  // behind; ignored, the write fails with EFBIG and is reported like a full disk.
  std::signal(SIGXFSZ, SIG_IGN);
}

}  // namespace arap
