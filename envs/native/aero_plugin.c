/* MuJoCo engine plugin "tailsitter.aero": the aerodynamic wrench inside every integrator stage.
 *
 * A passive-force plugin, one instance per aircraft body. MuJoCo calls compute() wherever it
 * evaluates forces: once per Euler or implicit step, at each of the 4 stages of an RK4 step,
 * under mj_forward, mujoco.rollout and mujoco.batch.Batch. It reads the body's planar state from
 * qpos/qvel, the wind from plugin_state (plugin_state.h), the thrust from the thrust actuator's
 * ctrl (or from plugin_state when the model has no thrust actuator, in which case the plugin
 * also applies thrust and pitch torque itself), and adds the wrench to qfrc_passive.
 *
 * Configuration (plugin attributes):
 *   params           the flat parameter array of aero_model.h, as space-separated numbers
 *   thrust_actuator  name of the thrust actuator ("" or absent: inputs in plugin_state)
 *   torque_actuator  name of the pitch-torque actuator (needed iff thrust_actuator is given)
 *
 * The body must be a child of the world with its centre of mass at its frame origin, no
 * rotation, and exactly three joints in this order: slide along world x, slide along world z,
 * hinge about world -y (positive = nose-up). Its generalized forces are then (F_x, F_z, M).
 *
 * No global state: parameters are parsed from the model into plugin_data (per MjData) and
 * re-parsed if the MjData is stepped with another model; per-simulation quantities live in
 * plugin_state. Other models and the mjcb_* callbacks are untouched.
 */
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "aero_model.h"
#include "plugin_state.h"

typedef struct {
  const mjModel* model; /* the model the fields below were read from */
  ts_airframe airframe;
  int body;
  int qadr[3];          /* qpos addresses of x, z, pitch */
  int dadr[3];          /* dof addresses of x, z, pitch */
  int thrust_actuator;  /* -1: the plugin applies TS_S_THRUST and TS_S_TORQUE */
} ts_plugin_data;

static const char* const ts_attributes[] = {"params", "thrust_actuator", "torque_actuator"};

static int ts_nstate(const mjModel* m, int instance) {
  (void)m;
  (void)instance;
  return TS_NSTATE;
}

/* Parse the flat parameter array from the "params" attribute. */
static int ts_parse_params(const mjModel* m, int instance, ts_airframe* af, char* err, int errsz) {
  const char* text = mj_getPluginConfig(m, instance, "params");
  if (!text || !*text) {
    snprintf(err, errsz, "the 'params' attribute is missing");
    return -1;
  }
  double values[TS_MAX_PARAMS];
  int n = 0;
  const char* cursor = text;
  while (*cursor) {
    char* end;
    double v = strtod(cursor, &end);
    if (end == cursor) {
      while (*cursor == ' ' || *cursor == '\t' || *cursor == '\n') cursor++;
      if (*cursor) {
        snprintf(err, errsz, "'params' must be space-separated numbers, got '%.60s'", cursor);
        return -1;
      }
      break;
    }
    if (n == TS_MAX_PARAMS) {
      snprintf(err, errsz, "'params' has more than %d numbers", TS_MAX_PARAMS);
      return -1;
    }
    values[n++] = v;
    cursor = end;
  }
  return ts_airframe_init(af, values, n, err, errsz);
}

static int ts_actuator(const mjModel* m, int instance, const char* attribute) {
  const char* name = mj_getPluginConfig(m, instance, attribute);
  if (!name || !*name) return -1;
  return mj_name2id(m, mjOBJ_ACTUATOR, name);
}

static int ts_is_axis(const mjtNum* a, double x, double y, double z) {
  return a[0] == x && a[1] == y && a[2] == z;
}

/* Read everything the plugin needs from the model; 0 on success, -1 with a message. */
static int ts_bind(ts_plugin_data* pd, const mjModel* m, int instance, char* err, int errsz) {
  pd->model = NULL;
  if (ts_parse_params(m, instance, &pd->airframe, err, errsz) != 0) return -1;
  pd->body = -1;
  for (int b = 0; b < m->nbody; b++) {
    if (m->body_plugin[b] == instance) {
      pd->body = b;
      break;
    }
  }
  if (pd->body < 0) {
    snprintf(err, errsz, "the instance is not attached to a body (<body><plugin instance=.../>)");
    return -1;
  }
  int b = pd->body;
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
  for (int k = 0; k < 3; k++) {
    int j = m->body_jntadr[b] + k;
    const mjtNum* pos = m->jnt_pos + 3 * j;
    if (m->jnt_type[j] != types[k] || !ts_is_axis(m->jnt_axis + 3 * j, axes[k][0], axes[k][1], axes[k][2]) ||
        (k == 2 && !(pos[0] == 0 && pos[1] == 0 && pos[2] == 0))) {
      snprintf(err, errsz,
               "body %d: joints must be slide (1 0 0), slide (0 0 1), hinge (0 -1 0) at the CoM; joint %d is not", b,
               k);
      return -1;
    }
    pd->qadr[k] = m->jnt_qposadr[j];
    pd->dadr[k] = m->jnt_dofadr[j];
  }
  pd->thrust_actuator = ts_actuator(m, instance, "thrust_actuator");
  int torque_actuator = ts_actuator(m, instance, "torque_actuator");
  const char* thrust_name = mj_getPluginConfig(m, instance, "thrust_actuator");
  const char* torque_name = mj_getPluginConfig(m, instance, "torque_actuator");
  int thrust_given = thrust_name && *thrust_name, torque_given = torque_name && *torque_name;
  if ((thrust_given && pd->thrust_actuator < 0) || (torque_given && torque_actuator < 0)) {
    snprintf(err, errsz, "no actuator named '%s'", thrust_given && pd->thrust_actuator < 0 ? thrust_name : torque_name);
    return -1;
  }
  if (thrust_given != torque_given) {
    snprintf(err, errsz, "give both thrust_actuator and torque_actuator, or neither (inputs in plugin_state)");
    return -1;
  }
  if (mjDISABLED(mjDSBL_SPRING) && mjDISABLED(mjDSBL_DAMPER)) {
    snprintf(err, errsz, "passive forces are disabled (spring and damper), so the aerodynamics would not act");
    return -1;
  }
  pd->model = m;
  return 0;
}

static void ts_bind_or_error(ts_plugin_data* pd, const mjModel* m, int instance) {
  char err[300];
  if (ts_bind(pd, m, instance, err, sizeof(err)) != 0) {
    mju_error("tailsitter.aero plugin instance %d: %s", instance, err);
  }
}

static int ts_init(const mjModel* m, mjData* d, int instance) {
  ts_plugin_data* pd = (ts_plugin_data*)calloc(1, sizeof(ts_plugin_data));
  if (!pd) return -1;
  char err[300];
  if (ts_bind(pd, m, instance, err, sizeof(err)) != 0) {
    free(pd);
    mju_error("tailsitter.aero plugin instance %d: %s", instance, err);
    return -1;
  }
  d->plugin_data[instance] = (uintptr_t)pd;
  return 0;
}

static void ts_destroy(mjData* d, int instance) {
  free((void*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void ts_reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)m;
  (void)plugin_data;
  (void)instance;
  memset(plugin_state, 0, sizeof(mjtNum) * TS_NSTATE);
  plugin_state[TS_S_AERO_SCALE] = 1.0;
}

/* Wrench at the current qpos/qvel and time; returns the thrust it used [N]. */
static double ts_evaluate(const mjModel* m, const mjData* d, const ts_plugin_data* pd, double* st,
                          double* theta_out, double wrench[3]) {
  double theta = d->qpos[pd->qadr[2]];
  double vx = d->qvel[pd->dadr[0]], vz = d->qvel[pd->dadr[1]], q = d->qvel[pd->dadr[2]];
  double thrust = pd->thrust_actuator >= 0 ? d->ctrl[pd->thrust_actuator] : st[TS_S_THRUST];
  if (pd->thrust_actuator >= 0 && m->actuator_ctrllimited[pd->thrust_actuator]) {
    const mjtNum* range = m->actuator_ctrlrange + 2 * pd->thrust_actuator;
    thrust = thrust < range[0] ? range[0] : (thrust > range[1] ? range[1] : thrust);
  }
  double wx, wz;
  ts_wind_at(st, d->time, &wx, &wz);
  ts_surface_state surfaces[TS_MAX_SURFACES];
  ts_wrench(&pd->airframe, theta, vx, vz, q, wx, wz, thrust, st[TS_S_AERO_SCALE], wrench, surfaces);
  ts_write_outputs(st, d->time, wx, wz, wrench, surfaces, pd->airframe.nsurface);
  *theta_out = theta;
  return thrust;
}

static void ts_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  ts_plugin_data* pd = (ts_plugin_data*)d->plugin_data[instance];
  if (pd->model != m) ts_bind_or_error(pd, m, instance);
  double* st = d->plugin_state + m->plugin_stateadr[instance];
  double theta, wrench[3];
  double thrust = ts_evaluate(m, d, pd, st, &theta, wrench);
  double fx = wrench[0], fz = wrench[1], moment = wrench[2];
  if (pd->thrust_actuator < 0) {
    /* thrust along the nose n; torque nose-up, pushing eps*tau along -b = (sin, -cos) */
    double c = cos(theta), s = sin(theta), torque = st[TS_S_TORQUE], eps = pd->airframe.coupling;
    fx += thrust * c + eps * torque * s;
    fz += thrust * s - eps * torque * c;
    moment += torque;
  }
  d->qfrc_passive[pd->dadr[0]] += fx;
  d->qfrc_passive[pd->dadr[1]] += fz;
  d->qfrc_passive[pd->dadr[2]] += moment;
  /* crash detection: the highest CoM speed at any evaluation in contact with this body */
  for (int i = 0; i < d->ncon; i++) {
    const int* g = d->contact[i].geom;
    if ((g[0] >= 0 && m->geom_bodyid[g[0]] == pd->body) || (g[1] >= 0 && m->geom_bodyid[g[1]] == pd->body)) {
      double vx = d->qvel[pd->dadr[0]], vz = d->qvel[pd->dadr[1]];
      double speed = sqrt(vx * vx + vz * vz);
      if (speed > st[TS_S_CONTACT_SPEED]) st[TS_S_CONTACT_SPEED] = speed;
      break;
    }
  }
}

/* After the state update of a step: outputs at the new state, as the next step will see it. */
static void ts_advance(const mjModel* m, mjData* d, int instance) {
  ts_plugin_data* pd = (ts_plugin_data*)d->plugin_data[instance];
  if (pd->model != m) ts_bind_or_error(pd, m, instance);
  double theta, wrench[3];
  ts_evaluate(m, d, pd, d->plugin_state + m->plugin_stateadr[instance], &theta, wrench);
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
