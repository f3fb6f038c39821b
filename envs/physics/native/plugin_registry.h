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

#include <stdint.h>

#include "aero_model.h"

/* One instance's place in the model and its airframe, derived from the model by ts_bind. */
typedef struct {
  int body;         /* the aircraft body */
  int qadr[3];      /* qpos addresses of its x, z and pitch joints */
  int dadr[3];      /* their dof addresses */
  int userdata;     /* index of its thrust in mjData.userdata (its torque is the next entry) */
  int stateadr;     /* its plugin_state block: plugin_state[stateadr .. stateadr + TS_NSTATE) */
  ts_airframe airframe;
} ts_config;

/* The entry for (d, instance) that handle names, or NULL if the handle is not one of its live entry. */
const ts_config* ts_registry_find(uintptr_t handle, const void* d, int instance);

/* Store config as the entry of (d, instance): the one it already has (found by scanning if its
 * handle was lost) or a new one. Returns the handle (never 0), or 0 if no memory is left. */
uintptr_t ts_registry_bind(const void* d, int instance, const ts_config* config);

/* Free the entry of (d, instance), whether or not handle still names it. */
void ts_registry_release(uintptr_t handle, const void* d, int instance);

/* Live entries (for tests: a data's entries are freed with it). */
long ts_registry_live(void);

#endif  /* TAILSITTER_PLUGIN_REGISTRY_H_ */
