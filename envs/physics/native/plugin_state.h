/* The per-aircraft state of the aerodynamics plugin (MuJoCo's plugin_state) and the wind it holds.
 *
 * Everything that varies per simulation lives here, not in module globals, so that
 * mujoco.batch.Batch (which saves plugin_state with each simulation's state row) and several envs
 * in one process each fly their own aircraft. Python writes the inputs between steps; the plugin
 * writes the outputs. Slot names: ts_state_slot() in aero_api.c. (Thrust and torque are not here:
 * they are the aircraft's two entries of mjData.userdata, MuJoCo's own user input, which
 * mujoco.rollout and mujoco.batch.Batch set per step and per simulation.)
 *
 * No index and no parameter of the model is kept here: plugin_state is ordinary user-writable state
 * (data.plugin_state, mj_setState, rollout's initial states), so the plugin takes what it indexes
 * with and the parsed airframe from the model (plugin_registry.h). Whatever these slots hold, the
 * plugin reads only numbers from them, never an index, and clamps the one count (ngust).
 *
 * Slot TS_S_TAG holds TS_STATE_TAG after the plugin's reset (mj_resetData, ts_reset_states). A block
 * without it (all zeros, as in a state built by hand, garbage, or the layout of another version) is
 * not one the plugin reset: at its next evaluation the plugin resets it (so it flies as after
 * mj_resetData) and, unless it was all zeros, says so with mju_warning.
 *
 * Each aircraft keeps its own clock t [s] (local_time, 0 at its reset, advanced by the timestep
 * after every step exactly as MuJoCo advances mjData.time, and at the RK4 stages offset exactly
 * as MuJoCo offsets mjData.time), so that many aircraft in one model, each reset at its own
 * moment, see the same times as one aircraft alone. Wind [m/s], world frame, uniform in space:
 *   w(t) = (wind_x, wind_z)                                   constant part
 *        + sum_g a_g/2 (1 - cos(2 pi (t - start_g)/duration_g)) on [start_g, start_g + duration_g]
 *                                                             one-cosine gusts (MIL-F-8785C 3.7.4)
 *        + turbulence, linear in t between (turb_t0, turb_*0) and (turb_t1, turb_*1), held
 *          outside that interval (Python advances the Dryden filter once per control step).
 *
 * The actuators (actuators.h) of each aircraft: their parameters are inputs (written by Python at
 * each reset; all zeros, as after the plugin's reset, is the ideal actuator), their state (primed
 * flag, the channels' values at the start of the step, the ring of delayed commands) is written by
 * the plugin after every step and read by it: it is user state like the inputs (a copied block
 * flies on with it), not an output. What they apply after the step is an output.
 */
#ifndef TAILSITTER_PLUGIN_STATE_H_
#define TAILSITTER_PLUGIN_STATE_H_

#include <math.h>
#include <string.h>

#include "actuators.h"
#include "aero_model.h"

#define TS_MAX_GUSTS 4
#define TS_GUST_STRIDE 4      /* amplitude_x, amplitude_z [m/s], start [s], duration [s] */
#define TS_SURFACE_OUT_STRIDE 6 /* alpha [rad], airspeed [m/s], lift_x, lift_z, drag_x, drag_z [N] */

/* The value of slot TS_S_TAG in a block the plugin reset; a new one for every new layout. */
#define TS_STATE_TAG 0x1.5a7e2c3d9b1f5p+18 /* 354808.7... (layout 3: actuators) */

enum {
  TS_S_TAG = 0,         /* TS_STATE_TAG: this block was reset by the plugin (read-only for Python) */
  /* inputs, written by Python */
  TS_S_AERO_SCALE,      /* [-]    multiplier of every aerodynamic force; 1 after reset */
  TS_S_LOCAL_TIME,      /* [s]    the aircraft's clock at the start of the current step */
  TS_S_STEP_START,      /* [s]    mjData.time at the start of the current step */
  TS_S_OUTPUTS_AT,      /* [s]    after a step, the outputs are refreshed only from this clock time
                                  on (Python sets the end of its control step; 0: after every step) */
  TS_S_WIND_X,
  TS_S_WIND_Z,
  TS_S_TURB_T0,
  TS_S_TURB_T1,
  TS_S_TURB_X0,
  TS_S_TURB_Z0,
  TS_S_TURB_X1,
  TS_S_TURB_Z1,
  TS_S_NGUST,           /* gusts in use, 0..TS_MAX_GUSTS (other values are clamped) */
  TS_S_GUST,            /* TS_MAX_GUSTS rows of TS_GUST_STRIDE */
  TS_S_ACT_DELAY = TS_S_GUST + TS_MAX_GUSTS * TS_GUST_STRIDE, /* pure delay of both commands [physics
                                  steps], 0..TS_MAX_DELAY (other values are clamped) */
  TS_S_ACT_LAG,         /* 2: first-order time constants [s] of thrust and the pitch input (<= 0: none) */
  TS_S_ACT_RATE = TS_S_ACT_LAG + 2, /* 2: rate limits [N/s], [N m/s or rad/s] (<= 0 or inf: none) */
  /* actuator state, written and read by the plugin */
  TS_S_ACT_PRIMED = TS_S_ACT_RATE + 2, /* 1 once a step ran since the reset (0: the first step starts at rest) */
  TS_S_ACT_VALUE,       /* 2: thrust [N] and pitch input at the start of the current step */
  TS_S_ACT_HEAD = TS_S_ACT_VALUE + 2, /* ring index of the oldest delayed command */
  TS_S_ACT_QUEUE,       /* TS_MAX_DELAY rows of (thrust, pitch input): the last commands */
  /* outputs, written by the plugin */
  TS_S_CONTACT_SPEED = TS_S_ACT_QUEUE + 2 * TS_MAX_DELAY, /* peak CoM speed in ground contact [m/s] */
  TS_S_OUT_TIME,        /* time of the outputs below [s] */
  TS_S_OUT_THRUST,      /* thrust applied now [N] (the actuator's output) */
  TS_S_OUT_PITCH,       /* pitch input applied now: torque [N m] or elevator deflection [rad] */
  TS_S_OUT_ELEVATOR_MOMENT, /* the elevator's moment [N m] (surface elevator; 0 otherwise) */
  TS_S_OUT_WIND_X,
  TS_S_OUT_WIND_Z,
  TS_S_OUT_FORCE_X,     /* aerodynamic force [N] (world) */
  TS_S_OUT_FORCE_Z,
  TS_S_OUT_MOMENT,      /* aerodynamic moment about the CoM, nose-up [N m] */
  TS_S_OUT_SURFACE,     /* TS_MAX_SURFACES rows of TS_SURFACE_OUT_STRIDE */
  TS_NSTATE = TS_S_OUT_SURFACE + TS_MAX_SURFACES * TS_SURFACE_OUT_STRIDE
};

/* The block as the plugin's reset leaves it: zeros, aero_scale 1, the tag. */
static inline void ts_state_reset(double* st) {
  memset(st, 0, sizeof(double) * TS_NSTATE);
  st[TS_S_TAG] = TS_STATE_TAG;
  st[TS_S_AERO_SCALE] = 1.0;
}

/* 1 if the block was reset by the plugin (it carries the tag). */
static inline int ts_state_is_reset(const double* st) { return st[TS_S_TAG] == TS_STATE_TAG; }

/* 1 if every slot is +0 or -0 (a state built from zeros). */
static inline int ts_state_is_zero(const double* st) {
  for (int i = 0; i < TS_NSTATE; i++) {
    if (st[i] != 0.0) return 0;
  }
  return 1;
}

/* The number of gusts in use: slot TS_S_NGUST clamped to [0, TS_MAX_GUSTS] (NaN: 0), without
 * converting an out-of-range double to int. */
static inline int ts_state_ngust(const double* st) {
  double n = st[TS_S_NGUST];
  if (!(n >= 1.0)) return 0;
  if (n >= TS_MAX_GUSTS) return TS_MAX_GUSTS;
  return (int)n;
}

/* The stage offset c h [s] of this force evaluation into the current physics step, with c = 0
 * (Euler, implicit, RK4 stage 1), 1/2 or 1 (RK4 stages 2-4) read off mjData.time. */
static inline double ts_stage_offset(const double* st, double model_time, double timestep) {
  double c = 0.5 * round(2.0 * (model_time - st[TS_S_STEP_START]) / timestep);
  return c == 0.0 ? 0.0 : c * timestep;
}

/* The aircraft's time [s] at this force evaluation: its clock plus the stage offset. */
static inline double ts_local_time(const double* st, double model_time, double timestep) {
  double offset = ts_stage_offset(st, model_time, timestep);
  return offset == 0.0 ? st[TS_S_LOCAL_TIME] : st[TS_S_LOCAL_TIME] + offset;
}

/* 1 if both actuator channels are ideal and nothing is delayed (as after the plugin's reset). */
static inline int ts_actuators_ideal(const double* st) {
  return ts_delay_steps(st[TS_S_ACT_DELAY]) == 0 && ts_channel_is_ideal(st[TS_S_ACT_LAG], st[TS_S_ACT_RATE]) &&
         ts_channel_is_ideal(st[TS_S_ACT_LAG + 1], st[TS_S_ACT_RATE + 1]);
}

/* The command acting in this step: the one of `delay` steps ago (command: this step's, from
 * mjData.userdata; before the first step, and without delay, this step's). */
static inline const double* ts_acting_command(const double* st, const double* command) {
  int d = ts_delay_steps(st[TS_S_ACT_DELAY]);
  if (d == 0 || st[TS_S_ACT_PRIMED] != 1.0) return command;
  return st + TS_S_ACT_QUEUE + 2 * ts_ring_index(st[TS_S_ACT_HEAD], d);
}

/* What the actuators apply (thrust [N], pitch input) offset [s] into the current step, under this
 * step's command (thrust, pitch input) (out may not alias command). */
static inline void ts_actuator_outputs(const double* st, const double* command, double offset, double out[2]) {
  if (ts_actuators_ideal(st)) {
    out[0] = command[0];
    out[1] = command[1];
    return;
  }
  const double* u = ts_acting_command(st, command);
  const double* x0 = st[TS_S_ACT_PRIMED] == 1.0 ? st + TS_S_ACT_VALUE : u; /* first step: at rest */
  for (int k = 0; k < 2; k++) out[k] = ts_channel_at(x0[k], u[k], st[TS_S_ACT_LAG + k], st[TS_S_ACT_RATE + k], offset);
}

/* After a physics step of h [s] under command: the channels' values at its end become the next
 * step's start, the command joins the ring of delayed ones. */
static inline void ts_actuators_advance(double* st, const double* command, double h) {
  if (ts_actuators_ideal(st)) return;
  double next[2];
  ts_actuator_outputs(st, command, h, next);
  int d = ts_delay_steps(st[TS_S_ACT_DELAY]);
  if (d > 0) {
    double* queue = st + TS_S_ACT_QUEUE;
    int head = ts_ring_index(st[TS_S_ACT_HEAD], d);
    if (st[TS_S_ACT_PRIMED] != 1.0) { /* as if the first command had always been given */
      for (int i = 0; i < d; i++) {
        queue[2 * i] = command[0];
        queue[2 * i + 1] = command[1];
      }
    }
    queue[2 * head] = command[0];
    queue[2 * head + 1] = command[1];
    st[TS_S_ACT_HEAD] = (head + 1) % d;
  }
  st[TS_S_ACT_VALUE] = next[0];
  st[TS_S_ACT_VALUE + 1] = next[1];
  st[TS_S_ACT_PRIMED] = 1.0;
}

/* Add one one-cosine gust (a row of TS_GUST_STRIDE: amplitude_x, amplitude_z [m/s], start [s],
 * duration [s]) at time t [s] to (x, z) [m/s]: a/2 (1 - cos(2 pi (t - start)/duration)) on
 * [start, start + duration], nothing outside it or for a duration that is not > 0. */
static inline void ts_gust_add(const double* gust, double t, double* x, double* z) {
  double s = t - gust[2], duration = gust[3];
  if (s >= 0.0 && s <= duration && duration > 0.0) {
    double f = 0.5 * (1.0 - cos(TS_TWO_PI * s / duration));
    *x += gust[0] * f;
    *z += gust[1] * f;
  }
}

/* Wind (wx, wz) [m/s] at time t [s] from the state slots. */
static inline void ts_wind_at(const double* st, double t, double* wx, double* wz) {
  double x = st[TS_S_WIND_X], z = st[TS_S_WIND_Z];
  int ngust = ts_state_ngust(st);
  for (int g = 0; g < ngust; g++) ts_gust_add(st + TS_S_GUST + g * TS_GUST_STRIDE, t, &x, &z);
  double t0 = st[TS_S_TURB_T0], t1 = st[TS_S_TURB_T1];
  double f = 0.0;
  if (t1 > t0) {
    f = (t - t0) / (t1 - t0);
    f = f < 0.0 ? 0.0 : (f > 1.0 ? 1.0 : f);
  }
  x += st[TS_S_TURB_X0] + f * (st[TS_S_TURB_X1] - st[TS_S_TURB_X0]);
  z += st[TS_S_TURB_Z0] + f * (st[TS_S_TURB_Z1] - st[TS_S_TURB_Z0]);
  *wx = x;
  *wz = z;
}

/* Per-surface states as rows of TS_SURFACE_OUT_STRIDE doubles: alpha, airspeed, lift, drag. */
static inline void ts_store_surfaces(double* out, const ts_surface_state* surfaces, int nsurface) {
  for (int i = 0; i < nsurface; i++) {
    double* o = out + i * TS_SURFACE_OUT_STRIDE;
    o[0] = surfaces[i].alpha;
    o[1] = surfaces[i].airspeed;
    o[2] = surfaces[i].lift[0];
    o[3] = surfaces[i].lift[1];
    o[4] = surfaces[i].drag[0];
    o[5] = surfaces[i].drag[1];
  }
}

/* Write the outputs: applied inputs, elevator moment, wind, wrench and per-surface state at time t. */
static inline void ts_write_outputs(double* st, double t, const double inputs[2], double elevator_moment, double wx,
                                    double wz, const double wrench[3], const ts_surface_state* surfaces,
                                    int nsurface) {
  st[TS_S_OUT_TIME] = t;
  st[TS_S_OUT_THRUST] = inputs[0];
  st[TS_S_OUT_PITCH] = inputs[1];
  st[TS_S_OUT_ELEVATOR_MOMENT] = elevator_moment;
  st[TS_S_OUT_WIND_X] = wx;
  st[TS_S_OUT_WIND_Z] = wz;
  st[TS_S_OUT_FORCE_X] = wrench[0];
  st[TS_S_OUT_FORCE_Z] = wrench[1];
  st[TS_S_OUT_MOMENT] = wrench[2];
  ts_store_surfaces(st + TS_S_OUT_SURFACE, surfaces, nsurface);
}

/* The aerodynamic wrench [N, N, N m] and the outputs of one aircraft at time t [s], state
 * (theta, vx, vz, q) and applied inputs (thrust [N], pitch input: a torque [N m], or the elevator's
 * deflection [rad] for a surface elevator): the evaluation the plugin makes at every force
 * evaluation (outputs 0: the elevator's moment is not computed) and after a step (outputs 1), and
 * the ctypes refresh makes for an aircraft reset outside mj_resetData. */
static inline void ts_evaluate_block(const ts_airframe* af, double* st, double t, double theta, double vx,
                                     double vz, double q, const double inputs[2], int outputs, double wrench[3]) {
  double wx, wz, elevator_moment = 0.0;
  ts_wind_at(st, t, &wx, &wz);
  ts_surface_state surfaces[TS_MAX_SURFACES];
  int surface_elevator = af->elevator >= 0;
  ts_wrench(af, theta, vx, vz, q, wx, wz, inputs[0], surface_elevator ? inputs[1] : 0.0, st[TS_S_AERO_SCALE], wrench,
            surfaces, outputs && surface_elevator ? &elevator_moment : NULL);
  ts_write_outputs(st, t, inputs, elevator_moment, wx, wz, wrench, surfaces, af->nsurface);
}

#endif  /* TAILSITTER_PLUGIN_STATE_H_ */
