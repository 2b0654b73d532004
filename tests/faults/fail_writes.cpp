// LD_PRELOAD shim for the fault-injection tests: a full disk under one folder.
//
// GLINT_FAULT_DIR=D    files whose path starts with D are affected (nothing else)
// GLINT_FAULT_BYTES=N  after N bytes written to such files by this process, write() and
//                      pwrite() write what still fits and then fail with ENOSPC (default 0)
// GLINT_FAULT_FSYNC=1  fsync() and fdatasync() of such files fail with EIO instead
//
// glint writes its outputs with write(2) (studies/files.h), so this reaches every one.
#include <dlfcn.h>
#include <cerrno>
#include <cstddef>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sys/types.h>
#include <unistd.h>

extern "C" {

static long long g_written = 0;

static int affected(int fd) {
  const char* dir = getenv("GLINT_FAULT_DIR");
  if (!dir || !*dir) return 0;
  char link[64], path[PATH_MAX];
  snprintf(link, sizeof link, "/proc/self/fd/%d", fd);
  const ssize_t n = readlink(link, path, sizeof path - 1);
  if (n <= 0) return 0;
  path[n] = 0;
  return strncmp(path, dir, strlen(dir)) == 0;
}

static long long limit(void) {
  const char* b = getenv("GLINT_FAULT_BYTES");
  return b ? atoll(b) : 0;
}

/* How much of n bytes may be written; -1 (errno ENOSPC) when none. */
static ssize_t allowance(int fd, size_t n) {
  if (getenv("GLINT_FAULT_FSYNC") || !affected(fd)) return ssize_t(n);
  const long long room = limit() - g_written;
  if (room <= 0) {
    errno = ENOSPC;
    return -1;
  }
  return ssize_t(n < std::size_t(room) ? n : std::size_t(room));
}

ssize_t write(int fd, const void* buf, size_t n) {
  static ssize_t (*real)(int, const void*, size_t) = nullptr;
  if (!real) real = reinterpret_cast<ssize_t (*)(int, const void*, size_t)>(dlsym(RTLD_NEXT, "write"));
  const ssize_t a = allowance(fd, n);
  if (a < 0) return -1;
  const ssize_t w = real(fd, buf, std::size_t(a));
  if (w > 0 && affected(fd)) g_written += w;
  return w;
}

ssize_t pwrite(int fd, const void* buf, size_t n, off_t off) {
  static ssize_t (*real)(int, const void*, size_t, off_t) = nullptr;
  if (!real) real = reinterpret_cast<ssize_t (*)(int, const void*, size_t, off_t)>(dlsym(RTLD_NEXT, "pwrite"));
  const ssize_t a = allowance(fd, n);
  if (a < 0) return -1;
  const ssize_t w = real(fd, buf, std::size_t(a), off);
  if (w > 0 && affected(fd)) g_written += w;
  return w;
}

static int syncFails(int fd) { return getenv("GLINT_FAULT_FSYNC") && affected(fd); }

int fsync(int fd) {
  static int (*real)(int) = nullptr;
  if (!real) real = reinterpret_cast<int (*)(int)>(dlsym(RTLD_NEXT, "fsync"));
  if (syncFails(fd)) {
    errno = EIO;
    return -1;
  }
  return real(fd);
}

int fdatasync(int fd) {
  static int (*real)(int) = nullptr;
  if (!real) real = reinterpret_cast<int (*)(int)>(dlsym(RTLD_NEXT, "fdatasync"));
  if (syncFails(fd)) {
    errno = EIO;
    return -1;
  }
  return real(fd);
}

}  // extern "C"
