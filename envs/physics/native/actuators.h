/* The actuators of a tail-sitter, in closed form (pure C, no MuJoCo).
 *
 * Two channels, thrust [N] and the pitch input (a torque [N m], or an elevator deflection [rad]
 * when the airframe flies a surface elevator, aero_model.h), each a first-order lag with time
 * constant lag [s] whose rate is limited to rate [unit/s]:
 *
 *     dx/dt = clip((u - x) / lag, -rate, rate)      (lag > 0, rate limited)
 *     dx/dt = (u - x) / lag                          (lag > 0, rate unlimited)
 *     dx/dt = rate sign(u - x) until x = u           (lag = 0, rate limited: a slew-rate limit)
 *     x = u                                          (lag = 0, rate unlimited: the ideal actuator)
 *
 * and both channels see the command u of `delay` whole physics steps ago (a pure delay). The
 * command is constant over a physics step (Python holds it over the control step; the delay
 * shifts it by whole steps), so x(t) within a step is known exactly: with a = |u - x(0)|, the
 * rate-limited ramp a - rate t lasts until a = rate lag, then the exponential rate lag
 * e^{-(t - t1)/lag} (ts_channel_at). The plugin evaluates it at each integrator stage's own time
 * offset (0, h/2, h/2, h for RK4), so every stage sees the actuator's exact output, as it sees an
 * exact gust: no error of the actuator's own integration, whatever the integrator; and at the
 * end of each physics step it moves the channel's state to x(h) (ts_actuators_advance).
 *
 * The state lives in plugin_state (plugin_state.h): the parameters (inputs written by Python at
 * each reset, per aircraft), a primed flag (0 after reset: the first step starts the actuators at
 * rest at its command, as if it had been held before), the channels' values at the start of the
 * current step, and a ring of the last `delay` commands. Whatever the slots hold, only numbers
 * are computed with them; the delay and the ring index are clamped before they index the ring.
 */
#ifndef TAILSITTER_ACTUATORS_H_
#define TAILSITTER_ACTUATORS_H_

#include <math.h>

#define TS_MAX_DELAY 32 /* physics steps */

/* 1 if a channel with these parameters is ideal (its output is its command). */
static inline int ts_channel_is_ideal(double lag, double rate) {
  return !(lag > 0.0) && !(rate > 0.0 && rate < INFINITY);
}

/* A channel's output t >= 0 [s] into a physics step that started at x0 under the command u, with
 * time constant lag [s] (<= 0 or NaN: none) and rate limit rate [unit/s] (<= 0, inf or NaN: none). */
static inline double ts_channel_at(double x0, double u, double lag, double rate, double t) {
  int lagged = lag > 0.0, limited = rate > 0.0 && rate < INFINITY;
  if (!lagged && !limited) return u;
  if (t == 0.0) return x0;
  double e = u - x0, a = fabs(e), left;
  if (e != e) return e; /* NaN in, NaN out */
  if (!lagged) {
    left = a - rate * t;
    if (!(left > 0.0)) return u; /* reached the command */
  } else if (!limited || a <= rate * lag) {
    left = a * exp(-t / lag);
  } else {
    double t1 = (a - rate * lag) / rate; /* end of the rate-limited ramp */
    left = t <= t1 ? a - rate * t : rate * lag * exp(-(t - t1) / lag);
  }
  return u - copysign(left, e);
}

/* Whole physics steps of delay: slot value clamped to [0, TS_MAX_DELAY] (NaN: 0), no conversion
 * of an out-of-range double. */
static inline int ts_delay_steps(double value) {
  if (!(value >= 1.0)) return 0;
  if (value >= TS_MAX_DELAY) return TS_MAX_DELAY;
  return (int)value;
}

/* The ring index for a delay of d > 0 steps: slot value if an integer-valued number in [0, d), else 0. */
static inline int ts_ring_index(double value, int d) {
  if (!(value >= 0.0 && value < d)) return 0;
  return (int)value;
}

#endif /* TAILSITTER_ACTUATORS_H_ */
