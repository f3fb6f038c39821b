/* MuJoCo's divergence warnings, kept from stdout and MUJOCO_LOG.TXT while a fleet steps.
 *
 * A single aircraft's MjData has its warning counters primed, so MuJoCo's first-time message is
 * never printed and the simulator reports a divergence through Python's warnings. A
 * mujoco.batch.Batch steps its simulations in per-thread data of its own, whose counters Python
 * cannot prime. For the duration of one Batch.step, ts_quiet_begin() installs ts_quiet as
 * mju_user_warning: the three divergence warnings (non-finite or huge qpos, qvel, qacc) are
 * counted and the last one kept, for Python to report; any other warning goes to the handler that
 * was installed before (a user's), or is printed and logged as MuJoCo's default does.
 * ts_quiet_end() puts the previous handler back and returns the count.
 */
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include <mujoco/mujoco.h>

static pthread_mutex_t ts_quiet_lock = PTHREAD_MUTEX_INITIALIZER;
static void (*ts_previous_warning)(const char*) = NULL;
static int ts_quiet_active = 0;
static int ts_divergences = 0;
static char ts_last_divergence[512] = "";

static void ts_quiet(const char* msg) {
  if (msg && strstr(msg, "Nan, Inf or huge value") != NULL) {
    pthread_mutex_lock(&ts_quiet_lock);
    ts_divergences++;
    snprintf(ts_last_divergence, sizeof(ts_last_divergence), "%s", msg);
    pthread_mutex_unlock(&ts_quiet_lock);
    return;
  }
  void (*previous)(const char*) = ts_previous_warning;
  if (previous) {
    previous(msg);
  } else {  /* MuJoCo's default (engine_util_errmem.c): log file, then stdout */
    mju_writeLog("WARNING", msg);
    printf("WARNING: %s\n\n", msg);
  }
}

/* Install the quiet handler (not nested: 0 on success, -1 if it is installed already). */
int ts_quiet_begin(void) {
  pthread_mutex_lock(&ts_quiet_lock);
  if (ts_quiet_active) {
    pthread_mutex_unlock(&ts_quiet_lock);
    return -1;
  }
  ts_quiet_active = 1;
  ts_divergences = 0;
  ts_last_divergence[0] = '\0';
  ts_previous_warning = mju_user_warning;
  mju_user_warning = ts_quiet;
  pthread_mutex_unlock(&ts_quiet_lock);
  return 0;
}

/* Put the previous handler back; the divergence warnings since ts_quiet_begin(), and the last one
 * in msg (msgsz bytes). */
int ts_quiet_end(char* msg, int msgsz) {
  pthread_mutex_lock(&ts_quiet_lock);
  if (ts_quiet_active && mju_user_warning == ts_quiet) mju_user_warning = ts_previous_warning;
  ts_quiet_active = 0;
  int count = ts_divergences;
  if (msg && msgsz > 0) snprintf(msg, (size_t)msgsz, "%s", ts_last_divergence);
  pthread_mutex_unlock(&ts_quiet_lock);
  return count;
}
