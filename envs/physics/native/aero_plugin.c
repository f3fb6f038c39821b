/* MuJoCo engine plugin "tailsitter.aero": the aerodynamic wrench inside every integrator stage.
 *
 * A passive-force plugin, one instance per aircraft body. MuJoCo calls compute() wherever it
 * evaluates forces: once per Euler or implicit step, at each of the 4 stages of an RK4 step,
 * under mj_forward, mujoco.rollout and mujoco.batch.Batch. It reads the body's planar state from
 * qpos/qvel, the wind from plugin_state (plugin_state.h) and the thrust and pitch torque from the
 * aircraft's two entries of mjData.userdata (MuJoCo's user input: rollout and Batch set it per
 * step and per simulation), passes them through the aircraft's actuators (actuators.h: lag, rate
 * limit, delay, in closed form at this stage's time; ideal unless Python set them), and adds to
 * qfrc_passive the whole wrench: thrust along the nose, the torque (with Hauser's torque-force
 * coupling) or, for a surface elevator, its deflection through the aerodynamics (aero_model.h),
 * the aerodynamic forces and their moments. After each step (advance) the actuators' state moves
 * to the step's end.
 * (No actuators: with one site actuator pair per aircraft, a model of many aircraft ran 2-5x
 * slower, the actuator moment matrix growing with the square of their number.)
 *
 * Configuration (plugin attributes; both required):
 *   params    the flat parameter array of aero_model.h, as numbers separated by white space
 *   userdata  index of this aircraft's thrust in mjData.userdata (its torque is the next entry): a
 *             decimal integer in [0, nuserdata - 2], digits only
 *
 * The instance must be attached to exactly one body, a child of the world with its centre of mass
 * at its frame origin, no rotation, and exactly three joints in this order: slide along world x,
 * slide along world z, hinge about world -y (positive = nose-up). Its generalized forces are then
 * (F_x, F_z, M). Passive forces must not be disabled.
 *
 * init checks all of it, as MuJoCo's own plugins do: a configuration that is refused is reported
 * with mju_warning (naming the attribute and what it accepts) and a failed init, which MuJoCo turns
 * into a failed compile or mj_makeData (in Python a ValueError carrying the message), never a crash.
 * What the plugin indexes with (body, qpos and dof addresses, userdata index, plugin_state block)
 * and the parsed airframe are derived from the model there and kept per (mjData, instance) in
 * plugin_registry.h, never read from plugin_state; every evaluation checks them against the
 * model's sizes and, if they do not fit or the handle in plugin_data is not this data's (an
 * unpickled MjData holds its original's), derives them from the model again. Other models and the
 * mjcb_* callbacks are untouched.
 */
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "aero_model.h"
#include "plugin_registry.h"
#include "plugin_state.h"

#define TS_ERRSZ 300

static const char* const ts_attributes[] = {"params", "userdata"};

static int ts_nstate(const mjModel* m, int instance) {
  (void)m;
  (void)instance;
  return TS_NSTATE;
}

static int ts_is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

/* An excerpt of a user's text for a message: at most 32 characters, printable ASCII as is, any
 * other byte as \xNN (so the message stays valid UTF-8 however the text was cut), "..." if cut. */
static const char* ts_quote(const char* text, char* out, int outsz) {
  static const char hex[] = "0123456789abcdef";
  int n = 0, shown = 0;
  for (const unsigned char* c = (const unsigned char*)(text ? text : ""); *c; c++, shown++) {
    if (shown == 32 || n > outsz - 8) {
      memcpy(out + n, "...", 3);
      n += 3;
      break;
    }
    if (*c >= 0x20 && *c < 0x7f) {
      out[n++] = (char)*c;
    } else {
      out[n++] = '\\';
      out[n++] = 'x';
      out[n++] = hex[*c >> 4];
      out[n++] = hex[*c & 15];
    }
  }
  out[n] = 0;
  return out;
}

/* Parse the flat parameter array from the "params" attribute. */
static int ts_parse_params(const mjModel* m, int instance, ts_airframe* af, char* err, int errsz) {
  const char* text = mj_getPluginConfig(m, instance, "params");
  if (!text || !*text) {
    snprintf(err, errsz, "the 'params' attribute is missing (the parameter array of aero_model.h)");
    return -1;
  }
  double values[TS_MAX_PARAMS];
  int n = 0;
  const char* cursor = text;
  for (;;) {
    while (ts_is_space(*cursor)) cursor++;
    if (!*cursor) break;
    if (n == TS_MAX_PARAMS) {
      snprintf(err, errsz, "'params' has more than %d numbers", TS_MAX_PARAMS);
      return -1;
    }
    char* end;
    double v = strtod(cursor, &end);
    if (end == cursor || (*end && !ts_is_space(*end))) {
      char excerpt[160];
      snprintf(err, errsz, "'params' must be numbers separated by white space, got '%s'",
               ts_quote(cursor, excerpt, sizeof(excerpt)));
      return -1;
    }
    values[n++] = v;
    cursor = end;
  }
  if (ts_airframe_init(af, values, n, err, errsz) != 0) return -1;
  return ts_airframe_check_range(af, err, errsz);
}

/* A decimal integer of digits only, in [0, max] (max >= 0), without overflow; 0 on success. */
static int ts_parse_index(const char* text, long max, long* out) {
  if (!text || !*text || max < 0) return -1;
  long v = 0;
  for (const char* c = text; *c; c++) {
    if (*c < '0' || *c > '9') return -1;
    long digit = *c - '0';
    if (v > max / 10 || (v == max / 10 && digit > max % 10)) return -1; /* v * 10 + digit > max */
    v = v * 10 + digit;
  }
  *out = v;
  return 0;
}

static int ts_is_axis(const mjtNum* a, double x, double y, double z) {
  return a[0] == x && a[1] == y && a[2] == z;
}

/* Everything the plugin needs, derived from the model and checked; 0 on success, -1 with a message. */
static int ts_bind(const mjModel* m, int instance, ts_config* config, char* err, int errsz) {
  memset(config, 0, sizeof(*config));
  if (instance < 0 || instance >= m->nplugin) {
    snprintf(err, errsz, "no such plugin instance (nplugin = %lld)", (long long)m->nplugin);
    return -1;
  }
  int stateadr = m->plugin_stateadr[instance];
  if (m->plugin_statenum[instance] != TS_NSTATE || stateadr < 0 || stateadr > m->npluginstate - TS_NSTATE) {
    snprintf(err, errsz, "its plugin_state block (%d slots at %d of %lld) is not the %d slots of this plugin",
             m->plugin_statenum[instance], stateadr, (long long)m->npluginstate, TS_NSTATE);
    return -1;
  }
  config->stateadr = stateadr;
  if (ts_parse_params(m, instance, &config->airframe, err, errsz) != 0) return -1;
  int b = -1, nbody = 0;
  for (mjtSize i = 0; i < m->nbody; i++) {
    if (m->body_plugin[i] == instance) {
      if (b < 0) b = (int)i;
      nbody++;
    }
  }
  if (nbody != 1) {
    snprintf(err, errsz,
             nbody ? "the instance is attached to %d bodies; one instance flies one aircraft body (give each "
                     "body its own instance)"
                   : "the instance is attached to %d bodies; attach it to the aircraft body "
                     "(<body><plugin instance=.../></body>)",
             nbody);
    return -1;
  }
  for (mjtSize i = 0; i < m->nactuator; i++) {
    if (m->actuator_plugin[i] == instance) {
      snprintf(err, errsz, "the instance is also used by actuator %lld; it is a passive-force plugin of one body",
               (long long)i);
      return -1;
    }
  }
  for (mjtSize i = 0; i < m->nsensor; i++) {
    if (m->sensor_plugin[i] == instance) {
      snprintf(err, errsz, "the instance is also used by sensor %lld; it is a passive-force plugin of one body",
               (long long)i);
      return -1;
    }
  }
  const mjtNum* quat = m->body_quat + 4 * b;
  if (m->body_parentid[b] != 0 || m->body_jntnum[b] != 3 || m->body_ipos[3 * b] != 0 ||
      m->body_ipos[3 * b + 1] != 0 || m->body_ipos[3 * b + 2] != 0 ||
      !(quat[0] == 1 && quat[1] == 0 && quat[2] == 0 && quat[3] == 0)) {
    snprintf(err, errsz,
             "body %d must be a child of the world, unrotated, with its CoM at its origin and 3 joints", b);
    return -1;
  }
  const int types[3] = {mjJNT_SLIDE, mjJNT_SLIDE, mjJNT_HINGE};
  const double axes[3][3] = {{1, 0, 0}, {0, 0, 1}, {0, -1, 0}};
  config->body = b;
  for (int k = 0; k < 3; k++) {
    int j = m->body_jntadr[b] + k;
    if (j < 0 || j >= m->njnt) {
      snprintf(err, errsz, "body %d: joint address %d is outside the model's %lld joints", b, j, (long long)m->njnt);
      return -1;
    }
    const mjtNum* pos = m->jnt_pos + 3 * j;
    if (m->jnt_type[j] != types[k] || !ts_is_axis(m->jnt_axis + 3 * j, axes[k][0], axes[k][1], axes[k][2]) ||
        (k == 2 && !(pos[0] == 0 && pos[1] == 0 && pos[2] == 0))) {
      snprintf(err, errsz,
               "body %d: joints must be slide (1 0 0), slide (0 0 1), hinge (0 -1 0) at the CoM; joint %d is not", b,
               k);
      return -1;
    }
    int qadr = m->jnt_qposadr[j], dadr = m->jnt_dofadr[j];
    if (qadr < 0 || qadr >= m->nq || dadr < 0 || dadr >= m->nv) {
      snprintf(err, errsz, "body %d: joint %d's addresses (qpos %d, dof %d) are outside nq = %lld, nv = %lld", b, k,
               qadr, dadr, (long long)m->nq, (long long)m->nv);
      return -1;
    }
    config->qadr[k] = qadr;
    config->dadr[k] = dadr;
  }
  const char* text = mj_getPluginConfig(m, instance, "userdata");
  long adr, max = (long)m->nuserdata - 2;
  if (max > INT_MAX - 2) max = INT_MAX - 2; /* kept as an int */
  if (ts_parse_index(text, max, &adr) != 0) {
    char excerpt[160];
    snprintf(err, errsz,
             "'userdata' must be the index of this aircraft's (thrust, torque) in mjData.userdata: a decimal "
             "integer (digits only) in [0, nuserdata - 2] with nuserdata = %lld, got '%s'",
             (long long)m->nuserdata, ts_quote(text, excerpt, sizeof(excerpt)));
    return -1;
  }
  config->userdata = (int)adr;
  if (mjDISABLED(mjDSBL_SPRING) && mjDISABLED(mjDSBL_DAMPER)) {
    snprintf(err, errsz, "passive forces are disabled (spring and damper), so the aerodynamics would not act");
    return -1;
  }
  return 0;
}

static int ts_init(const mjModel* m, mjData* d, int instance) {
  ts_config config;
  char err[TS_ERRSZ];
  if (ts_bind(m, instance, &config, err, sizeof(err)) != 0) {
    mju_warning("tailsitter.aero plugin instance %d: %s", instance, err);
    return -1;
  }
  uintptr_t handle = ts_registry_bind(d, instance, &config);
  if (!handle) {
    mju_warning("tailsitter.aero plugin instance %d: out of memory for its configuration", instance);
    return -1;
  }
  d->plugin_data[instance] = handle;
  return 0;
}

static void ts_destroy(mjData* d, int instance) {
  ts_registry_release(d->plugin_data[instance], d, instance);
  d->plugin_data[instance] = 0;
}

static void ts_reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)m;
  (void)plugin_data;
  (void)instance;
  ts_state_reset(plugin_state);
}

/* 1 if what config indexes with fits the model m (it was derived from this data's model; m may be
 * another with the same sizes, as Batch's per-simulation models are). */
static int ts_fits(const mjModel* m, const ts_config* c, int instance) {
  int qmax = c->qadr[0] > c->qadr[1] ? c->qadr[0] : c->qadr[1];
  int dmax = c->dadr[0] > c->dadr[1] ? c->dadr[0] : c->dadr[1];
  qmax = qmax > c->qadr[2] ? qmax : c->qadr[2];
  dmax = dmax > c->dadr[2] ? dmax : c->dadr[2];
  return c->body >= 0 && c->body < m->nbody && m->body_plugin[c->body] == instance && qmax < m->nq &&
         dmax < m->nv && c->userdata <= m->nuserdata - 2 && c->stateadr <= m->npluginstate - TS_NSTATE;
}

/* The configuration derived from the model again and stored as this data's entry (NULL, with a
 * warning, if the model no longer binds): the rare path of ts_config_of, out of line. */
static __attribute__((noinline)) const ts_config* ts_rebind(const mjModel* m, mjData* d, int instance) {
  ts_config fresh;
  char err[TS_ERRSZ];
  if (ts_bind(m, instance, &fresh, err, sizeof(err)) != 0) {
    mju_warning("tailsitter.aero plugin instance %d: %s; no aerodynamic force applied", instance, err);
    return NULL;
  }
  fresh.fits = m;
  uintptr_t handle = ts_registry_bind(d, instance, &fresh);
  d->plugin_data[instance] = handle;
  const ts_config* c = handle ? ts_registry_find(handle, d, instance) : NULL;
  if (!c) mju_warning("tailsitter.aero plugin instance %d: out of memory; no aerodynamic force applied", instance);
  return c;
}

/* This data's configuration of the instance: its entry if the handle names it and it fits the
 * model, else derived from the model again. */
static inline const ts_config* ts_config_of(const mjModel* m, mjData* d, int instance) {
  ts_config* c = ts_registry_find(d->plugin_data[instance], d, instance);
  if (c && c->fits == m) return c;
  if (c && ts_fits(m, c, instance)) {
    c->fits = m;
    return c;
  }
  return ts_rebind(m, d, instance);
}

/* Reset a block the plugin did not reset (plugin_state.h), saying so unless it was all zeros. */
static __attribute__((noinline)) void ts_adopt(double* st, int instance) {
  if (!ts_state_is_zero(st)) {
    mju_warning("tailsitter.aero plugin instance %d: its plugin_state block was not written by the plugin's "
                "reset (slot 0 is %g, not the tag %.17g), so it is reset to mj_resetData's values; build states "
                "from mj_getState after mj_resetData",
                instance, st[TS_S_TAG], TS_STATE_TAG);
  }
  ts_state_reset(st);
}

/* The instance's plugin_state block; one the plugin did not reset is reset now. */
static inline double* ts_block(mjData* d, const ts_config* c, int instance) {
  double* st = d->plugin_state + c->stateadr;
  if (!ts_state_is_reset(st)) ts_adopt(st, instance);
  return st;
}

static void ts_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  const ts_config* c = ts_config_of(m, d, instance);
  if (!c) return;
  double* st = ts_block(d, c, instance);
  const ts_airframe* af = &c->airframe;
  double theta = d->qpos[c->qadr[2]];
  double inputs[2], aero[3], total[3];
  int dx = c->dadr[0], dz = c->dadr[1];
  double offset = ts_stage_offset(st, d->time, m->opt.timestep);
  double t = offset == 0.0 ? st[TS_S_LOCAL_TIME] : st[TS_S_LOCAL_TIME] + offset;
  ts_actuator_outputs(st, d->userdata + c->userdata, offset, inputs); /* what the actuators apply now */
  ts_evaluate_block(af, st, t, theta, d->qvel[dx], d->qvel[dz], d->qvel[c->dadr[2]], inputs, 0, aero);
  /* a surface elevator's deflection acts through the aerodynamics; a torque input directly */
  ts_applied_wrench(af, theta, inputs[0], af->elevator >= 0 ? 0.0 : inputs[1], aero, total);
  d->qfrc_passive[dx] += total[0];
  d->qfrc_passive[dz] += total[1];
  d->qfrc_passive[c->dadr[2]] += total[2];
  /* crash detection: the highest CoM speed at any evaluation in contact with this body */
  int body = c->body;
  mjtSize ngeom = m->ngeom;
  for (int i = 0; i < d->ncon; i++) {
    const int* g = d->contact[i].geom;
    if ((g[0] >= 0 && g[0] < ngeom && m->geom_bodyid[g[0]] == body) ||
        (g[1] >= 0 && g[1] < ngeom && m->geom_bodyid[g[1]] == body)) {
      double vx = d->qvel[dx], vz = d->qvel[dz];
      double speed = sqrt(vx * vx + vz * vz);
      if (speed > st[TS_S_CONTACT_SPEED]) st[TS_S_CONTACT_SPEED] = speed;
      break;
    }
  }
}

/* After the state update of a step: the aircraft's clock moves on as mjData.time did, and the
 * outputs are computed at the new state, as the next step will see it (from TS_S_OUTPUTS_AT on:
 * the last substep of a control step). */
static void ts_advance(const mjModel* m, mjData* d, int instance) {
  const ts_config* c = ts_config_of(m, d, instance);
  if (!c) return;
  double* st = ts_block(d, c, instance);
  double h = m->opt.timestep;
  const mjtNum* command = d->userdata + c->userdata;
  ts_actuators_advance(st, command, h);
  st[TS_S_LOCAL_TIME] += h;
  st[TS_S_STEP_START] = d->time;
  if (st[TS_S_LOCAL_TIME] < st[TS_S_OUTPUTS_AT] - 0.5 * h) return;
  double wrench[3], inputs[2];
  ts_actuator_outputs(st, command, 0.0, inputs);
  ts_evaluate_block(&c->airframe, st, ts_local_time(st, d->time, h), d->qpos[c->qadr[2]], d->qvel[c->dadr[0]],
                    d->qvel[c->dadr[1]], d->qvel[c->dadr[2]], inputs, 1, wrench);
}

mjPLUGIN_LIB_INIT(tailsitter_aero) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = "tailsitter.aero";
  plugin.capabilityflags |= mjPLUGIN_PASSIVE;
  plugin.nattribute = sizeof(ts_attributes) / sizeof(ts_attributes[0]);
  plugin.attributes = ts_attributes;
  plugin.nstate = ts_nstate;
  plugin.init = ts_init;
  plugin.destroy = ts_destroy;
  plugin.reset = ts_reset;
  plugin.compute = ts_compute;
  plugin.advance = ts_advance;
  mjp_registerPlugin(&plugin);
}

/* The MuJoCo header version this library was compiled against (mjVERSION_HEADER). */
int ts_mujoco_header_version(void) { return mjVERSION_HEADER; }

/* Live per-(mjData, instance) configurations (tests: they are freed with their data). */
long ts_plugin_live_configs(void) { return ts_registry_live(); }
