/* The per-aircraft state of the aerodynamics plugin (MuJoCo's plugin_state) and the wind it holds.
 *
 * Everything that varies per simulation lives here, not in module globals or plugin_data, so
 * that mujoco.batch.Batch (which saves plugin_state with each simulation's state row) and
 * several envs in one process each fly their own aircraft. Python writes the inputs between
 * steps; the plugin writes the outputs. Slot names: ts_state_slot() in aero_api.c. (Thrust and
 * torque are not here: they are the aircraft's two entries of mjData.userdata, MuJoCo's own
 * user input, which mujoco.rollout and mujoco.batch.Batch set per step and per simulation.)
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
 */
#ifndef TAILSITTER_PLUGIN_STATE_H_
#define TAILSITTER_PLUGIN_STATE_H_

#include <math.h>

#include "aero_model.h"

#define TS_MAX_GUSTS 4
#define TS_GUST_STRIDE 4      /* amplitude_x, amplitude_z [m/s], start [s], duration [s] */
#define TS_SURFACE_OUT_STRIDE 6 /* alpha [rad], airspeed [m/s], lift_x, lift_z, drag_x, drag_z [N] */

enum {
  /* inputs, written by Python */
  TS_S_AERO_SCALE = 0,  /* [-]    multiplier of every aerodynamic force; 1 after reset */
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
  TS_S_NGUST,
  TS_S_GUST,
  /* outputs, written by the plugin */
  TS_S_CONTACT_SPEED = TS_S_GUST + TS_MAX_GUSTS * TS_GUST_STRIDE, /* peak CoM speed in ground contact [m/s] */
  TS_S_OUT_TIME,        /* time of the outputs below [s] */
  TS_S_OUT_WIND_X,
  TS_S_OUT_WIND_Z,
  TS_S_OUT_FORCE_X,     /* aerodynamic force [N] (world) */
  TS_S_OUT_FORCE_Z,
  TS_S_OUT_MOMENT,      /* aerodynamic moment about the CoM, nose-up [N m] */
  TS_S_OUT_SURFACE,
  /* the model's configuration, written by the plugin at every reset (read-only for Python) */
  TS_S_BINDING = TS_S_OUT_SURFACE + TS_MAX_SURFACES * TS_SURFACE_OUT_STRIDE, /* see ts_binding */
  TS_S_AIRFRAME = TS_S_BINDING + 8,  /* the parsed ts_airframe */
  TS_NSTATE = TS_S_AIRFRAME + TS_AIRFRAME_DOUBLES
};

/* Where the aircraft is in the model: body id, qpos and dof addresses of its x, z and pitch
 * joints, and the index of its (thrust [N], torque [N m]) in mjData.userdata. */
typedef struct {
  double body;
  double qadr[3];
  double dadr[3];
  double userdata;
} ts_binding;
_Static_assert(sizeof(ts_binding) == 8 * sizeof(double), "ts_binding is 8 doubles");

/* The aircraft's time [s] at this force evaluation: its clock plus the stage offset c h, with c
 * = 0 (Euler, implicit, RK4 stage 1), 1/2 or 1 (RK4 stages 2-4) read off mjData.time. */
static inline double ts_local_time(const double* st, double model_time, double timestep) {
  double c = 0.5 * round(2.0 * (model_time - st[TS_S_STEP_START]) / timestep);
  return c == 0.0 ? st[TS_S_LOCAL_TIME] : st[TS_S_LOCAL_TIME] + c * timestep;
}

/* Wind (wx, wz) [m/s] at time t [s] from the state slots. */
static inline void ts_wind_at(const double* st, double t, double* wx, double* wz) {
  double x = st[TS_S_WIND_X], z = st[TS_S_WIND_Z];
  int ngust = (int)st[TS_S_NGUST];
  if (ngust > TS_MAX_GUSTS) ngust = TS_MAX_GUSTS;
  for (int g = 0; g < ngust; g++) {
    const double* gust = st + TS_S_GUST + g * TS_GUST_STRIDE;
    double s = t - gust[2], duration = gust[3];
    if (s >= 0.0 && s <= duration && duration > 0.0) {
      double f = 0.5 * (1.0 - cos(TS_TWO_PI * s / duration));
      x += gust[0] * f;
      z += gust[1] * f;
    }
  }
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

/* Write the outputs: wind, wrench and per-surface state at time t. */
static inline void ts_write_outputs(double* st, double t, double wx, double wz, const double wrench[3],
                                    const ts_surface_state* surfaces, int nsurface) {
  st[TS_S_OUT_TIME] = t;
  st[TS_S_OUT_WIND_X] = wx;
  st[TS_S_OUT_WIND_Z] = wz;
  st[TS_S_OUT_FORCE_X] = wrench[0];
  st[TS_S_OUT_FORCE_Z] = wrench[1];
  st[TS_S_OUT_MOMENT] = wrench[2];
  ts_store_surfaces(st + TS_S_OUT_SURFACE, surfaces, nsurface);
}

#endif  /* TAILSITTER_PLUGIN_STATE_H_ */
