#include "thread_settings.hpp"

#include <mutex>

#include <dlfcn.h>

namespace arap::detail {

namespace {

using GetInt = int (*)();
using SetInt = void (*)(int);

struct Runtime {
  GetInt getLevels = nullptr, getBlasThreads = nullptr;
  SetInt setLevels = nullptr, setBlasThreads = nullptr;
  Runtime() {
    getLevels = reinterpret_cast<GetInt>(dlsym(RTLD_DEFAULT, "omp_get_max_active_levels"));
    setLevels = reinterpret_cast<SetInt>(dlsym(RTLD_DEFAULT, "omp_set_max_active_levels"));
    getBlasThreads = reinterpret_cast<GetInt>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
    setBlasThreads = reinterpret_cast<SetInt>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
    if (!getLevels || !setLevels) {
      getLevels = nullptr;
      setLevels = nullptr;
    }
    if (!getBlasThreads || !setBlasThreads) {
      getBlasThreads = nullptr;
      setBlasThreads = nullptr;
    }
  }
};

const Runtime& runtime() {
  static const Runtime r;
  return r;
}

// This thread's scopes and the OpenMP setting its outermost one found.
thread_local int threadDepth = 0;
thread_local int savedLevels = 0;

// The process's scopes and the OpenBLAS thread count the first one found.
std::mutex blasMutex;
int blasDepth = 0;
int savedBlasThreads = 0;

}  // namespace

CholmodThreadScope::CholmodThreadScope() {
  const Runtime& r = runtime();
  if (threadDepth++ == 0 && r.getLevels) {
    savedLevels = r.getLevels();
    if (savedLevels != 0) r.setLevels(0);
  }
  if (r.getBlasThreads) {
    std::lock_guard lock(blasMutex);
    if (blasDepth++ == 0) {
      savedBlasThreads = r.getBlasThreads();
      if (savedBlasThreads != 1) r.setBlasThreads(1);
    }
  }
}

CholmodThreadScope::~CholmodThreadScope() {
  const Runtime& r = runtime();
  if (r.getBlasThreads) {
    std::lock_guard lock(blasMutex);
    if (--blasDepth == 0 && savedBlasThreads != 1) r.setBlasThreads(savedBlasThreads);
  }
  if (--threadDepth == 0 && r.getLevels && savedLevels != 0) r.setLevels(savedLevels);
}

}  // namespace arap::detail
