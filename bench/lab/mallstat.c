// Preloaded into a service by soak.sh (LD_PRELOAD): every DERIVLAB_MALLSTAT_PERIOD_S seconds
// (default 5) a thread appends glibc's view of the heap to the file DERIVLAB_MALLSTAT, so that
// memory the program holds (allocated bytes) can be told apart from resident pages the
// allocator or a library's buffers happen to touch. Columns (kB): arena (sbrk'd heap of all
// arenas), in_use (allocated from arenas), free (free in arenas), mmapped (chunks served by
// mmap), keepcost (releasable top of the main arena). With DERIVLAB_MALLSTAT_TRIM=1 each sample
// is followed by malloc_trim(0) and a second line (trimmed = 1) taken after it.
#define _GNU_SOURCE
#include <malloc.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

static const char *mallstat_path;
static unsigned mallstat_period_s = 5;
static int mallstat_trim;

static void mallstat_line(FILE *f, double t, int trimmed) {
  const struct mallinfo2 m = mallinfo2();
  fprintf(f, "%.1f,%d,%zu,%zu,%zu,%zu,%zu\n", t, trimmed, m.arena / 1024, m.uordblks / 1024,
          m.fordblks / 1024, m.hblkhd / 1024, m.keepcost / 1024);
}

static void *mallstat_thread(void *arg) {
  (void)arg;
  struct timespec t0;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  FILE *f = fopen(mallstat_path, "w");
  if (f == NULL) {
    perror(mallstat_path);
    return NULL;
  }
  fprintf(f, "t_s,trimmed,arena_kb,in_use_kb,free_kb,mmapped_kb,keepcost_kb\n");
  for (;;) {
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    const double t = (double)(now.tv_sec - t0.tv_sec) + 1e-9 * (double)(now.tv_nsec - t0.tv_nsec);
    mallstat_line(f, t, 0);
    if (mallstat_trim) {
      malloc_trim(0);
      mallstat_line(f, t, 1);
    }
    fflush(f);
    sleep(mallstat_period_s);
  }
  return NULL;
}

__attribute__((constructor)) static void mallstat_start(void) {
  mallstat_path = getenv("DERIVLAB_MALLSTAT");
  if (mallstat_path == NULL || mallstat_path[0] == '\0') return;
  const char *period = getenv("DERIVLAB_MALLSTAT_PERIOD_S");
  if (period != NULL && atoi(period) > 0) mallstat_period_s = (unsigned)atoi(period);
  const char *trim = getenv("DERIVLAB_MALLSTAT_TRIM");
  mallstat_trim = trim != NULL && trim[0] == '1';
  pthread_t thread;
  if (pthread_create(&thread, NULL, mallstat_thread, NULL) == 0) pthread_detach(thread);
}
