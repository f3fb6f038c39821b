/* What the plugin indexes with and the parsed airframe, per (mjData, instance), out of plugin_state.
 *
 * MuJoCo's own plugins keep such things in a C++ object that mjData.plugin_data points to. A raw
 * pointer there is not safe for us: MuJoCo's Python bindings pickle mjData.plugin_data by value
 * (an unpickled MjData, in this process or another, would hold the original's pointer) and the
 * field is a writable array in Python. So plugin_data holds a *handle* into the table below
 * (slot + 1 in the low 32 bits, the entry's generation in the high 32 bits), and an entry is
 * used only if it is live, was made for this very mjData (its address, compared, never
 * dereferenced) and instance, and has the handle's generation. Any other handle (zero, garbage, a
 * pickled one) is not trusted: the caller re-derives the configuration from the model
 * (ts_registry_bind), which reuses this data's own entry when it has one.
 *
 * Lookups take no lock (a handful of loads); making, re-binding and freeing entries take one
 * mutex. Entries live in pages that are never moved or freed, so a lookup racing with a new
 * page sees either the page or NULL.
 */
#ifndef TAILSITTER_PLUGIN_REGISTRY_H_
#define TAILSITTER_PLUGIN_REGISTRY_H_

#include <stdatomic.h>
#include <stdint.h>

#include "aero_model.h"

/* One instance's place in the model and its airframe, derived from the model by ts_bind. */
typedef struct {
  int body;         /* the aircraft body */
  int qadr[3];      /* qpos addresses of its x, z and pitch joints */
  int dadr[3];      /* their dof addresses */
  int userdata;     /* index of its thrust in mjData.userdata (its torque is the next entry) */
  int stateadr;     /* its plugin_state block: plugin_state[stateadr .. stateadr + TS_NSTATE) */
  const void* fits; /* the last model these indices were checked against (a model's sizes never
                       change), so that the check runs once per model, not per evaluation */
  ts_airframe airframe;
} ts_config;

#define TS_PAGE_BITS 8
#define TS_PAGE_SIZE (1 << TS_PAGE_BITS)
#define TS_MAX_PAGES 65536 /* 16.7 M entries: one per aircraft per live mjData */

typedef struct {
  _Atomic uintptr_t owner; /* the mjData's address (0: free); published last, with release */
  int instance;
  uint32_t generation;
  int next_free;
  ts_config config;
} ts_entry;

extern __attribute__((visibility("hidden"))) _Atomic(ts_entry*) ts_registry_pages[TS_MAX_PAGES];

/* The entry for (d, instance) that handle names, or NULL if the handle is not one of its live
 * entry. Only d's own thread may write to it (its owner check makes other threads see NULL).
 * Inline: it runs at every force evaluation. */
static inline ts_config* ts_registry_find(uintptr_t handle, const void* d, int instance) {
  uint32_t low = (uint32_t)(handle & 0xffffffffu);
  if (low == 0 || low > (uint32_t)TS_MAX_PAGES * TS_PAGE_SIZE) return NULL;
  uint32_t slot = low - 1;
  ts_entry* page = atomic_load_explicit(&ts_registry_pages[slot >> TS_PAGE_BITS], memory_order_acquire);
  if (!page) return NULL;
  ts_entry* e = page + (slot & (TS_PAGE_SIZE - 1));
  if (atomic_load_explicit(&e->owner, memory_order_acquire) != (uintptr_t)d) return NULL;
  /* owned by d: written by d's own init or re-bind, which happened before this call */
  if (e->instance != instance || e->generation != (uint32_t)(handle >> 32)) return NULL;
  return &e->config;
}

/* Store config as the entry of (d, instance): the one it already has (found by scanning if its
 * handle was lost) or a new one. Returns the handle (never 0), or 0 if no memory is left. */
__attribute__((visibility("hidden"))) uintptr_t ts_registry_bind(const void* d, int instance, const ts_config* config);

/* Free the entry of (d, instance), whether or not handle still names it. */
__attribute__((visibility("hidden"))) void ts_registry_release(uintptr_t handle, const void* d, int instance);

/* Live entries (for tests: a data's entries are freed with it). */
__attribute__((visibility("hidden"))) long ts_registry_live(void);

#endif  /* TAILSITTER_PLUGIN_REGISTRY_H_ */
