/* MuJoCo engine plugin "tailsitter.aero": the aerodynamic wrench inside every integrator stage.
 *
 * A passive-force plugin, one instance per aircraft body. MuJoCo calls compute() wherever it
 * evaluates forces: once per Euler or implicit step, at each of the 4 stages of an RK4 step,
 * under mj_forward, mujoco.rollout and mujoco.batch.Batch. It reads the body's planar state from
 * qpos/qvel, the wind from plugin_state (plugin_state.h) and the thrust and pitch torque from the
 * aircraft's two entries of mjData.userdata (MuJoCo's user input: rollout and Batch set it per
 * step and per simulation), and adds to qfrc_passive the whole wrench: thrust along the nose,
 * the torque (with Hauser's torque-force coupling), the aerodynamic forces and their moments.
 * (No actuators: with one site actuator pair per aircraft, a model of many aircraft ran 2-5x
 * slower, the actuator moment matrix growing with the square of their number.)
 *
 * Configuration (plugin attributes):
 *   params    the flat parameter array of aero_model.h, as space-separated numbers
 *   userdata  index of this aircraft's thrust in mjData.userdata (its torque is the next entry)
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
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "aero_model.h"
#include "plugin_state.h"

static const char* const ts_attributes[] = {"params", "userdata"};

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
  const char* text = mj_getPluginConfig(m, instance, "userdata");
  char* end = NULL;
  long adr = text && *text ? strtol(text, &end, 10) : -1;
  if (!text || !*text || *end || adr < 0 || adr + 2 > m->nuserdata) {
    snprintf(err, errsz, "'userdata' must be the index of this aircraft's (thrust, torque) in userdata "
             "(nuserdata = %d), got '%s'", m->nuserdata, text ? text : "");
    return -1;
  }
  binding->userdata = adr;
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

/* Aerodynamic wrench at the current qpos/qvel, the aircraft's time and the thrust, written to the outputs. */
static void ts_evaluate(const mjModel* m, const mjData* d, const ts_binding* b, const ts_airframe* af, double* st,
                        double theta, double thrust, double wrench[3]) {
  double vx = d->qvel[(int)b->dadr[0]], vz = d->qvel[(int)b->dadr[1]], q = d->qvel[(int)b->dadr[2]];
  double t = ts_local_time(st, d->time, m->opt.timestep);
  double wx, wz;
  ts_wind_at(st, t, &wx, &wz);
  ts_surface_state surfaces[TS_MAX_SURFACES];
  ts_wrench(af, theta, vx, vz, q, wx, wz, thrust, st[TS_S_AERO_SCALE], wrench, surfaces);
  ts_write_outputs(st, t, wx, wz, wrench, surfaces, (int)af->nsurface);
}

static void ts_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  double* st = d->plugin_state + m->plugin_stateadr[instance];
  /* the configuration blocks are doubles only: read in place (compiled with -fno-strict-aliasing) */
  const ts_binding* b = (const ts_binding*)(st + TS_S_BINDING);
  const ts_airframe* af = (const ts_airframe*)(st + TS_S_AIRFRAME);
  double theta = d->qpos[(int)b->qadr[2]];
  const mjtNum* input = d->userdata + (int)b->userdata;
  double thrust = input[0], torque = input[1], wrench[3];
  ts_evaluate(m, d, b, af, st, theta, thrust, wrench);
  /* thrust along the nose n; torque nose-up, pushing eps*tau along -b = (sin, -cos) */
  double c = cos(theta), s = sin(theta), eps = af->coupling;
  int dx = (int)b->dadr[0], dz = (int)b->dadr[1];
  d->qfrc_passive[dx] += wrench[0] + thrust * c + eps * torque * s;
  d->qfrc_passive[dz] += wrench[1] + thrust * s - eps * torque * c;
  d->qfrc_passive[(int)b->dadr[2]] += wrench[2] + torque;
  /* crash detection: the highest CoM speed at any evaluation in contact with this body */
  int body = (int)b->body;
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

/* After the state update of a step: the aircraft's clock moves on as mjData.time did, and the
 * outputs are computed at the new state, as the next step will see it (from TS_S_OUTPUTS_AT on:
 * the last substep of a control step). */
static void ts_advance(const mjModel* m, mjData* d, int instance) {
  double* st = d->plugin_state + m->plugin_stateadr[instance];
  double h = m->opt.timestep;
  st[TS_S_LOCAL_TIME] += h;
  st[TS_S_STEP_START] = d->time;
  if (st[TS_S_LOCAL_TIME] < st[TS_S_OUTPUTS_AT] - 0.5 * h) return;
  const ts_binding* b = (const ts_binding*)(st + TS_S_BINDING);
  const ts_airframe* af = (const ts_airframe*)(st + TS_S_AIRFRAME);
  double wrench[3];
  ts_evaluate(m, d, b, af, st, d->qpos[(int)b->qadr[2]], d->userdata[(int)b->userdata], wrench);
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
