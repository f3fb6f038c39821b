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
 * No global state and no plugin_data: init only checks the configuration; reset parses it into
 * plugin_state (the ts_binding and ts_airframe blocks), which MuJoCo copies, saves, pickles and
 * batches by value with the rest of the simulation's state. Other models and the mjcb_*
 * callbacks are untouched.
 */
#include <string.h>

#include <mujoco/mujoco.h>

#include "aero_model.h"
#include "plugin_state.h"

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

/* Id of the actuator named by an attribute: -1 when the attribute is empty, -2 when unknown. */
static int ts_actuator(const mjModel* m, int instance, const char* attribute, const char** name) {
  *name = mj_getPluginConfig(m, instance, attribute);
  if (!*name || !**name) return -1;
  int id = mj_name2id(m, mjOBJ_ACTUATOR, *name);
  return id < 0 ? -2 : id;
}

static int ts_is_axis(const mjtNum* a, double x, double y, double z) {
  return a[0] == x && a[1] == y && a[2] == z;
}

/* Read the configuration and the aircraft's place in the model; 0 on success, -1 with a message. */
static int ts_bind(const mjModel* m, int instance, ts_binding* binding, ts_airframe* af, char* err, int errsz) {
  if (ts_parse_params(m, instance, af, err, errsz) != 0) return -1;
  int b = -1;
  for (int i = 0; i < m->nbody; i++) {
    if (m->body_plugin[i] == instance) {
      b = i;
      break;
    }
  }
  if (b < 0) {
    snprintf(err, errsz, "the instance is not attached to a body (<body><plugin instance=.../>)");
    return -1;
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
  binding->body = b;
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
    binding->qadr[k] = m->jnt_qposadr[j];
    binding->dadr[k] = m->jnt_dofadr[j];
  }
  const char *thrust_name, *torque_name;
  int thrust = ts_actuator(m, instance, "thrust_actuator", &thrust_name);
  int torque = ts_actuator(m, instance, "torque_actuator", &torque_name);
  if (thrust == -2 || torque == -2) {
    snprintf(err, errsz, "no actuator named '%s'", thrust == -2 ? thrust_name : torque_name);
    return -1;
  }
  if ((thrust >= 0) != (torque >= 0)) {
    snprintf(err, errsz, "give both thrust_actuator and torque_actuator, or neither (inputs in plugin_state)");
    return -1;
  }
  binding->thrust_actuator = thrust;
  if (mjDISABLED(mjDSBL_SPRING) && mjDISABLED(mjDSBL_DAMPER)) {
    snprintf(err, errsz, "passive forces are disabled (spring and damper), so the aerodynamics would not act");
    return -1;
  }
  return 0;
}

static int ts_init(const mjModel* m, mjData* d, int instance) {
  ts_binding binding;
  ts_airframe af;
  char err[300];
  if (ts_bind(m, instance, &binding, &af, err, sizeof(err)) != 0) {
    mju_error("tailsitter.aero plugin instance %d: %s", instance, err);
    return -1;
  }
  d->plugin_data[instance] = 0;
  return 0;
}

static void ts_reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  (void)plugin_data;
  memset(plugin_state, 0, sizeof(mjtNum) * TS_NSTATE);
  plugin_state[TS_S_AERO_SCALE] = 1.0;
  ts_binding binding;
  ts_airframe af;
  char err[300];
  if (ts_bind(m, instance, &binding, &af, err, sizeof(err)) != 0) {
    mju_error("tailsitter.aero plugin instance %d: %s", instance, err);
    return;
  }
  memcpy(plugin_state + TS_S_BINDING, &binding, sizeof(binding));
  memcpy(plugin_state + TS_S_AIRFRAME, &af, sizeof(af));
}

/* Wrench at the current qpos/qvel and time, written to the outputs; returns the thrust [N]. */
static double ts_evaluate(const mjModel* m, const mjData* d, const ts_binding* b, const ts_airframe* af,
                          double* st, double* theta, double wrench[3]) {
  *theta = d->qpos[(int)b->qadr[2]];
  double vx = d->qvel[(int)b->dadr[0]], vz = d->qvel[(int)b->dadr[1]], q = d->qvel[(int)b->dadr[2]];
  int actuator = (int)b->thrust_actuator;
  double thrust = actuator >= 0 ? d->ctrl[actuator] : st[TS_S_THRUST];
  if (actuator >= 0 && m->actuator_ctrllimited[actuator]) {
    const mjtNum* range = m->actuator_ctrlrange + 2 * actuator;
    thrust = thrust < range[0] ? range[0] : (thrust > range[1] ? range[1] : thrust);
  }
  double wx, wz;
  ts_wind_at(st, d->time, &wx, &wz);
  ts_surface_state surfaces[TS_MAX_SURFACES];
  ts_wrench(af, *theta, vx, vz, q, wx, wz, thrust, st[TS_S_AERO_SCALE], wrench, surfaces);
  ts_write_outputs(st, d->time, wx, wz, wrench, surfaces, (int)af->nsurface);
  return thrust;
}

static void ts_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  double* st = d->plugin_state + m->plugin_stateadr[instance];
  ts_binding b;
  ts_airframe af;
  memcpy(&b, st + TS_S_BINDING, sizeof(b));
  memcpy(&af, st + TS_S_AIRFRAME, sizeof(af));
  double theta, wrench[3];
  double thrust = ts_evaluate(m, d, &b, &af, st, &theta, wrench);
  double fx = wrench[0], fz = wrench[1], moment = wrench[2];
  if (b.thrust_actuator < 0) {
    /* thrust along the nose n; torque nose-up, pushing eps*tau along -b = (sin, -cos) */
    double c = cos(theta), s = sin(theta), torque = st[TS_S_TORQUE], eps = af.coupling;
    fx += thrust * c + eps * torque * s;
    fz += thrust * s - eps * torque * c;
    moment += torque;
  }
  int dx = (int)b.dadr[0], dz = (int)b.dadr[1];
  d->qfrc_passive[dx] += fx;
  d->qfrc_passive[dz] += fz;
  d->qfrc_passive[(int)b.dadr[2]] += moment;
  /* crash detection: the highest CoM speed at any evaluation in contact with this body */
  int body = (int)b.body;
  for (int i = 0; i < d->ncon; i++) {
    const int* g = d->contact[i].geom;
    if ((g[0] >= 0 && m->geom_bodyid[g[0]] == body) || (g[1] >= 0 && m->geom_bodyid[g[1]] == body)) {
      double vx = d->qvel[dx], vz = d->qvel[dz];
      double speed = sqrt(vx * vx + vz * vz);
      if (speed > st[TS_S_CONTACT_SPEED]) st[TS_S_CONTACT_SPEED] = speed;
      break;
    }
  }
}

/* After the state update of a step: outputs at the new state, as the next step will see it. */
static void ts_advance(const mjModel* m, mjData* d, int instance) {
  double* st = d->plugin_state + m->plugin_stateadr[instance];
  ts_binding b;
  ts_airframe af;
  memcpy(&b, st + TS_S_BINDING, sizeof(b));
  memcpy(&af, st + TS_S_AIRFRAME, sizeof(af));
  double theta, wrench[3];
  ts_evaluate(m, d, &b, &af, st, &theta, wrench);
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
  plugin.reset = ts_reset;
  plugin.compute = ts_compute;
  plugin.advance = ts_advance;
  mjp_registerPlugin(&plugin);
}

/* The MuJoCo header version this library was compiled against (mjVERSION_HEADER). */
int ts_mujoco_header_version(void) { return mjVERSION_HEADER; }
