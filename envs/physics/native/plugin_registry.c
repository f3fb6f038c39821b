/* The table of plugin_registry.h: entries in pages of TS_PAGE_SIZE, found by handle without a lock
 * (ts_registry_find, inline in the header); made, re-bound and freed under one mutex. */
#include "plugin_registry.h"

#include <pthread.h>
#include <stdlib.h>

__attribute__((visibility("hidden"))) _Atomic(ts_entry*) ts_registry_pages[TS_MAX_PAGES];
static pthread_mutex_t ts_lock = PTHREAD_MUTEX_INITIALIZER;
static int ts_used;          /* slots handed out so far (free or not); under ts_lock */
static int ts_free = -1;     /* head of the free list; under ts_lock */
static uint32_t ts_generation; /* under ts_lock */
static _Atomic long ts_nlive;

static ts_entry* ts_slot(int slot) {
  ts_entry* page = atomic_load_explicit(&ts_registry_pages[slot >> TS_PAGE_BITS], memory_order_acquire);
  return page ? page + (slot & (TS_PAGE_SIZE - 1)) : NULL;
}

static uintptr_t ts_handle(int slot, const ts_entry* e) {
  return ((uintptr_t)e->generation << 32) | (uintptr_t)(uint32_t)(slot + 1);
}

/* The slot of (d, instance), or -1; under ts_lock. */
static int ts_scan(const void* d, int instance) {
  for (int slot = 0; slot < ts_used; slot++) {
    ts_entry* e = ts_slot(slot);
    if (atomic_load_explicit(&e->owner, memory_order_relaxed) == (uintptr_t)d && e->instance == instance) {
      return slot;
    }
  }
  return -1;
}

/* A free slot (its page allocated), or -1; under ts_lock. */
static int ts_take(void) {
  if (ts_free >= 0) {
    int slot = ts_free;
    ts_free = ts_slot(slot)->next_free;
    return slot;
  }
  if (ts_used >= TS_MAX_PAGES * TS_PAGE_SIZE) return -1;
  int page = ts_used >> TS_PAGE_BITS;
  if (!atomic_load_explicit(&ts_registry_pages[page], memory_order_relaxed)) {
    ts_entry* fresh = calloc(TS_PAGE_SIZE, sizeof(ts_entry));
    if (!fresh) return -1;
    atomic_store_explicit(&ts_registry_pages[page], fresh, memory_order_release);
  }
  return ts_used++;
}

uintptr_t ts_registry_bind(const void* d, int instance, const ts_config* config) {
  uintptr_t handle = 0;
  pthread_mutex_lock(&ts_lock);
  int slot = ts_scan(d, instance);
  if (slot >= 0) {
    ts_entry* e = ts_slot(slot);
    e->config = *config; /* only d's own thread reads it */
    handle = ts_handle(slot, e);
  } else if ((slot = ts_take()) >= 0) {
    ts_entry* e = ts_slot(slot);
    e->instance = instance;
    if (++ts_generation == 0) ts_generation = 1; /* never 0 */
    e->generation = ts_generation;
    e->next_free = -1;
    e->config = *config;
    atomic_store_explicit(&e->owner, (uintptr_t)d, memory_order_release);
    atomic_fetch_add(&ts_nlive, 1);
    handle = ts_handle(slot, e);
  }
  pthread_mutex_unlock(&ts_lock);
  return handle;
}

void ts_registry_release(uintptr_t handle, const void* d, int instance) {
  pthread_mutex_lock(&ts_lock);
  int slot = -1;
  if (ts_registry_find(handle, d, instance)) {
    slot = (int)((uint32_t)(handle & 0xffffffffu) - 1);
  } else {
    slot = ts_scan(d, instance);
  }
  if (slot >= 0) {
    ts_entry* e = ts_slot(slot);
    atomic_store_explicit(&e->owner, 0, memory_order_release);
    e->next_free = ts_free;
    ts_free = slot;
    atomic_fetch_sub(&ts_nlive, 1);
  }
  pthread_mutex_unlock(&ts_lock);
}

long ts_registry_live(void) { return atomic_load(&ts_nlive); }

/* fork() while another thread holds the lock would leave the child's copy locked forever: the
 * lock is taken around fork and released on both sides. */
static void ts_prefork(void) { pthread_mutex_lock(&ts_lock); }
static void ts_postfork(void) { pthread_mutex_unlock(&ts_lock); }

__attribute__((constructor)) static void ts_registry_atfork(void) {
  pthread_atfork(ts_prefork, ts_postfork, ts_postfork);
}
