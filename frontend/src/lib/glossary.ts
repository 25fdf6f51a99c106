/**
 * The dashboard's glossary: for each field name the API uses, a human label, its unit and
 * a definition (SPEC §1–§3, the runtime's telemetry record, the review's evidence). The
 * live readouts, the battery table and the review page show the definition as a tooltip.
 */

export interface Term {
  label: string;
  /** "" for counts, flags and enumerations */
  unit: string;
  definition: string;
}

export const GLOSSARY: Record<string, Term> = {
  // --- the runtime's telemetry record (one per published loop tick) ---
  seq: { label: "sequence number", unit: "", definition: "the record's number in the unit's telemetry ring; a jump means records were lost before the dashboard read them" },
  tick: { label: "loop tick", unit: "", definition: "the 1 ms loop's tick count since the unit's worker started" },
  t_s: { label: "time", unit: "s", definition: "the driver's sample time of the record (in the live view: seconds since the view started)" },
  reference_deg: { label: "reference", unit: "°", definition: "the plate angle the control law is asked to hold; empty when no reference is active" },
  sensor1_deg: { label: "sensor 1 (primary)", unit: "°", definition: "plate angle from the primary position sensor, as the controller sees it (with noise and quantisation); 0° closed, 90° fully open" },
  sensor2_deg: { label: "sensor 2 (redundant)", unit: "°", definition: "plate angle from the redundant sensor; the plausibility check compares it with sensor 1" },
  voltage_v: { label: "commanded voltage", unit: "V", definition: "the motor voltage asked for this tick: the law's output, the experiment's sample or the open-loop setpoint" },
  applied_v: { label: "applied voltage", unit: "V", definition: "the motor voltage the driver reports applying, after its limits (±12 V unless configured)" },
  compensated_v: { label: "compensated voltage", unit: "V", definition: "the control law's voltage with the dead-zone compensation (b_u or b_l) added; empty when no law runs" },
  current_a: { label: "motor current", unit: "A", definition: "the armature current the driver measures (supply limit 5 A)" },
  b_u_v: { label: "b_u, opening edge", unit: "V", definition: "the motor voltage needed to leave limp-home towards opening, as the law currently estimates it (nominal +1.05 V)" },
  b_l_v: { label: "b_l, closing edge", unit: "V", definition: "the motor voltage needed to leave limp-home towards closing, as the law currently estimates it (nominal −1.20 V)" },
  dzpos_deg: { label: "dead-zone position", unit: "°", definition: "the limp-home angle the law uses to switch between its above and below controllers (nominal 17.5°)" },
  region: { label: "controller region", unit: "", definition: "which linear controller acts: 0 above the dead-zone, 1 below, −1 when no law runs" },
  driver_faults: { label: "driver faults", unit: "", definition: "the fault bits the driver reported with this sample (0: none)" },
  runtime_faults: { label: "latched faults", unit: "", definition: "the loop's latched fault bits (overrun, watchdog, plausibility, …); any bit keeps the motor off until a reset" },
  mode: { label: "mode", unit: "", definition: "the loop's mode: 0 off (motor disabled), 1 open-loop voltage, 2 closed loop, 3 experiment" },

  // --- the step battery's metrics (SPEC §2, scored on sensor 1) ---
  delay_ms: { label: "delay", unit: "ms", definition: "time from the command until the angle first reaches 10 % of the step; limit ≤ 20 ms" },
  step_time_ms: { label: "step time", unit: "ms", definition: "from the first 10 % to the first 90 % crossing of the step; limit ≤ 20 ms below 3 %angle, ≤ 40 ms up to 10 %angle, ≤ 60 ms above" },
  overshoot_pct: { label: "overshoot", unit: "%", definition: "largest excursion beyond the target in the step's direction, in % of the step size; limit ≤ 5 %" },
  settling_ms: { label: "settling time", unit: "ms", definition: "the last time the angle leaves the band max(2 % of the step, 0.10 %angle) around the target; limit ≤ 200 ms" },
  ss_error_pct: { label: "steady-state error", unit: "%angle", definition: "mean |angle − reference| over the last 100 ms of the 400 ms step window, in %angle (1 %angle = 0.9°); limit < 0.10 %angle" },
  group: { label: "group", unit: "", definition: "where the step lies relative to the dead-zone: above, below, or through it (SPEC §3)" },
  step: { label: "step", unit: "°", definition: "the step's settled start angle → its target angle" },
  pass: { label: "result", unit: "", definition: "pass when every item of the step meets its SPEC §2 limit" },

  // --- the review page's evidence ---
  battery_passed: { label: "step battery", unit: "", definition: "steps of the SPEC §3 battery that met every SPEC §2 limit, of the steps run on this set's law" },
  fit_percent: { label: "model fit", unit: "%", definition: "how much of the measured response the identified model reproduces (100 % = exactly; normalised root-mean-square error fit)" },
  fr_max_db_vs_fra: { label: "largest gain error vs FRA", unit: "dB", definition: "the largest difference between the model's gain and the gain a frequency-response analysis measured" },
  residual_acf_ok: { label: "residuals white", unit: "", definition: "whether the model's residuals pass the 99 % whiteness test (nothing systematic left unexplained)" },
  gain_margin_db: { label: "gain margin", unit: "dB", definition: "how much the loop gain may grow before the closed loop becomes unstable" },
  phase_margin_deg: { label: "phase margin", unit: "°", definition: "how much extra phase lag the loop tolerates at its crossover before it becomes unstable" },
  amplitude_deg: { label: "limit-cycle amplitude", unit: "°", definition: "the amplitude of the sustained oscillation the simulated closed loop shows near the dead-zone (0: none)" },
  temperature_c: { label: "temperature", unit: "°C", definition: "the unit's temperature during the battery (motor resistance rises +0.39 %/K)" },

  // --- the live view's loop health ---
  period_s: { label: "loop period", unit: "s", definition: "the control loop's sample period (1 ms)" },
  lateness_p50_s: { label: "lateness p50", unit: "s", definition: "median time by which a tick started after its deadline" },
  lateness_p99_s: { label: "lateness p99", unit: "s", definition: "99th percentile of the ticks' lateness: 1 in 100 ticks starts later than this" },
  lateness_max_s: { label: "lateness max", unit: "s", definition: "the latest any tick has started since the worker started" },
  overruns: { label: "overruns", unit: "", definition: "ticks that missed their deadline; more than 3 in a row latch an OVERRUN fault" },
  compute_max_s: { label: "compute max", unit: "s", definition: "the longest time one tick spent computing (law and driver)" },
  ticks: { label: "ticks", unit: "", definition: "loop ticks run since the worker started" },
  watchdog_trips: { label: "watchdog trips", unit: "", definition: "times the watchdog switched the motor off because the loop's heartbeat stalled" },

  // --- plot legends that are not API fields ---
  plot_model: { label: "model", unit: "", definition: "the identified linear model's response, computed from its state-space matrices" },
  plot_fra: { label: "FRA", unit: "", definition: "the frequency-response analysis: the plant's gain and phase measured with sine excitation at each frequency" },
  plot_measured: { label: "measured", unit: "", definition: "the angle the unit's sensor recorded during the validation experiment" },
  plot_simulated: { label: "model (simulated)", unit: "", definition: "the identified model driven with the same voltages as the measurement" },
  plot_rising: { label: "rising voltage", unit: "", definition: "the slow voltage sweep upwards: where the plate leaves limp-home towards opening marks b_u" },
  plot_falling: { label: "falling voltage", unit: "", definition: "the slow voltage sweep downwards: where the plate leaves limp-home towards closing marks b_l" },
  plot_confidence: { label: "99 % band", unit: "", definition: "the 99 % confidence band of a white sequence's correlation; values outside it show structure the model misses" },
  plot_envelope: { label: "SPEC §2 envelope", unit: "°", definition: "where the angle may be after the step command: the delay, step-time, overshoot and settling limits as bounds over time" },
  plot_loop_gain: { label: "|L|, loop gain", unit: "dB", definition: "the open loop's gain (controller times plant); where it crosses 0 dB is the crossover" },
  plot_sensitivity: { label: "|S|, sensitivity", unit: "dB", definition: "how much of a disturbance remains in the closed loop: 1/|1+L|; its peak is the inverse of the stability margin" },
  plot_nyquist: { label: "Nyquist curve of G", unit: "", definition: "the linear part's frequency response in the complex plane, as the describing-function analysis uses it" },
  plot_minus_inverse_n: { label: "−1/N(A)", unit: "", definition: "the negative inverse of the dead-zone's describing function over amplitude A; where it meets the Nyquist curve a limit cycle is predicted" },
  plot_truth: { label: "simulator truth", unit: "", definition: "the simulated unit's true value (a labelled comparison: the control code never reads it)" },
  plot_complementary: { label: "|T|, complementary sensitivity", unit: "dB", definition: "how the closed loop follows the reference: L/(1+L); it rolls off above the bandwidth" },
  plot_loop_phase: { label: "∠L, loop phase", unit: "°", definition: "the open loop's phase; its distance from −180° at the crossover is the phase margin" },
  plot_previous: { label: "previous design", unit: "", definition: "the same curve of the previous design run, for comparison" },
  plot_mirror: { label: "ω < 0", unit: "", definition: "the Nyquist curve's mirror image for negative frequencies" },
  plot_unit_circle: { label: "unit circle about −1", unit: "", definition: "points at distance 1 from −1: a curve outside it has |S| < 1 at every frequency" },
  plot_critical: { label: "−1", unit: "", definition: "the critical point; the Nyquist curve must not encircle it" },
  plot_limit_cycle: { label: "predicted limit cycle", unit: "", definition: "where the Nyquist curve meets −1/N(A): the amplitude and frequency of a predicted oscillation, stable or unstable" },
  plot_correlation: { label: "correlation", unit: "", definition: "the residuals' normalised autocorrelation (ACF) or cross-correlation with the input (CCF) over the lag" },
  plot_lag: { label: "lag", unit: "samples", definition: "the shift between the correlated sequences, in samples of the period" },
  omega_rad_s: { label: "angular frequency ω", unit: "rad/s", definition: "the frequency of a sine component, 2π times the frequency in Hz" },
  gain_db: { label: "gain", unit: "dB", definition: "the response's amplitude relative to its input, 20·log10 |G|" },
  phase_deg: { label: "phase", unit: "°", definition: "the response's phase shift relative to its input" },

  // --- job metrics (the raw tables under each job's result) ---
  passed: { label: "steps passed", unit: "", definition: "steps of the battery that met every SPEC §2 limit" },
  total: { label: "steps run", unit: "", definition: "steps of the SPEC §3 battery this run ran (16 for the whole battery)" },
  groups_passed: { label: "group result", unit: "", definition: "pass when every step of the group (above, below or through the dead-zone) met every SPEC §2 limit" },
  group_steps_passed: { label: "steps passed", unit: "", definition: "the group's steps that met every SPEC §2 limit, of the group's steps run" },
  controller: { label: "controller", unit: "", definition: "the control law the run used: a preset (thesis, tuned) or a design from a run or a parameter set" },
  wall_time_s: { label: "run time", unit: "s", definition: "how long the job took on this machine, from start to finish" },
  seed: { label: "simulator seed", unit: "", definition: "the random seed of the simulator's noise; the same seed repeats the run exactly" },
  estimator: { label: "estimator", unit: "", definition: "how the dead-zone edges are estimated online: Kalman observer, recursive least squares (rls) or Lyapunov" },
  duration_s: { label: "duration", unit: "s", definition: "how long the experiment or recording ran, in loop time" },
  initial: { label: "initial values", unit: "", definition: "the estimates the run started from" },
  final: { label: "final values", unit: "", definition: "the estimates at the end of the run" },
  settled_s: { label: "settled after", unit: "s", definition: "the time after which every estimate stays close to its final value (empty: never settled)" },
  history: { label: "estimate history", unit: "", definition: "the estimates over time, as drawn on the convergence plot" },
  simulator_truth: { label: "simulator truth", unit: "", definition: "the simulated unit's true values, for a labelled comparison only; the control code never reads them" },
  method: { label: "method", unit: "", definition: "how the start-up calibration moved the plate: open-loop voltage ramps or closed-loop reference sweeps" },
  sides: { label: "sides", unit: "", definition: "the sides of the dead-zone measured: above (opening, b_u) and/or below (closing, b_l)" },
  side: { label: "side", unit: "", definition: "the side of the dead-zone: above (opening edge b_u) or below (closing edge b_l)" },
  duration_ms: { label: "duration", unit: "ms", definition: "how long the whole calibration took in loop time" },
  dead_zone_duration_ms: { label: "dead-zone search", unit: "ms", definition: "the part of the calibration spent finding the dead-zone edges" },
  scale_deg_per_v: { label: "primary sensor gain", unit: "°/V", definition: "degrees per volt of the primary sensor, from the two mechanical stops" },
  redundant_scale_deg_per_v: { label: "redundant sensor gain", unit: "°/V", definition: "degrees per volt of the redundant sensor, from the two mechanical stops" },
  limp_home_deg: { label: "limp-home", unit: "°", definition: "the angle the return springs hold the plate at with the motor off (nominal 17.5°)" },
  limp_home_error_deg: { label: "limp-home error vs truth", unit: "°", definition: "the measured limp-home minus the simulator's true one (a labelled comparison)" },
  results: { label: "per side", unit: "", definition: "the calibration's result for each side of the dead-zone" },
  b_v: { label: "edge voltage", unit: "V", definition: "the motor voltage at which the plate left limp-home on this side" },
  range_deg: { label: "angle range", unit: "°", definition: "the angles the plate covered while this side was measured" },
  error_b_pct: { label: "edge error vs truth", unit: "%", definition: "the measured edge voltage's error against the simulator's true one (a labelled comparison)" },
  stages: { label: "stages", unit: "", definition: "the commissioning's steps in order (calibration, rest, electrical, identification, design, adaptation, battery) and their results" },
  unit_time_s: { label: "unit time", unit: "s", definition: "how long the unit itself was driven, in loop time" },
  samples: { label: "samples", unit: "", definition: "records saved in the trace" },
  sample_interval_s: { label: "sample interval", unit: "s", definition: "time between two saved records (the loop period times the telemetry decimation)" },
  lost: { label: "records lost", unit: "", definition: "records the loop published that the recorder could not read in time (0: a gap-free trace)" },
  first_seq: { label: "first record", unit: "", definition: "the sequence number of the first telemetry record of the trace" },
  stopped_by: { label: "stopped by", unit: "", definition: "what ended the recording: a stop, its longest duration, or a worker restart" },
  label: { label: "note", unit: "", definition: "the note saved with the trace" },
  from_deg: { label: "from", unit: "°", definition: "the settled start angle of the step" },
  to_deg: { label: "to", unit: "°", definition: "the target angle of the step" },
  fails: { label: "failing items", unit: "", definition: "the SPEC §2 items this step missed, with the value and the limit" },
  identification_run_id: { label: "identification run", unit: "", definition: "the identification run whose models the design used" },
  h: { label: "sample period", unit: "s", definition: "the discrete models' sample period (1 ms)" },
  experiment_time_s: { label: "experiment time", unit: "s", definition: "how long the identification drove the unit" },
  hysteresis_v: { label: "edge hysteresis", unit: "V", definition: "the difference in edge voltage between entering and leaving the dead-zone" },
  gain_above_deg_per_v: { label: "static gain above", unit: "°/V", definition: "degrees of plate travel per volt above the dead-zone, from the sweep" },
  gain_below_deg_per_v: { label: "static gain below", unit: "°/V", definition: "degrees of plate travel per volt below the dead-zone, from the sweep" },
  friction: { label: "friction", unit: "", definition: "the voltages at which the plate breaks away and stops on each side (Coulomb friction)" },
  breakaway_above_v: { label: "breakaway above", unit: "V", definition: "the voltage at which the plate starts to move above the dead-zone" },
  breakaway_below_v: { label: "breakaway below", unit: "V", definition: "the voltage at which the plate starts to move below the dead-zone" },
  stop_above_v: { label: "stop above", unit: "V", definition: "the voltage at which the moving plate stops above the dead-zone" },
  stop_below_v: { label: "stop below", unit: "V", definition: "the voltage at which the moving plate stops below the dead-zone" },
  transient: { label: "step transients", unit: "", definition: "open-loop voltage steps at several angles: rise time, gain and delay" },
  angle_deg: { label: "angle", unit: "°", definition: "the plate angle (0° closed, 90° fully open)" },
  rise_10_90_ms: { label: "rise time 10–90 %", unit: "ms", definition: "time from 10 % to 90 % of the open-loop step response" },
  static_gain_deg_per_v: { label: "static gain", unit: "°/V", definition: "the settled change of angle per volt of the open-loop step" },
  model: { label: "model", unit: "", definition: "the reduced discrete state-space model (A, B, C, D) of this side" },
  order_full: { label: "full model order", unit: "", definition: "the state dimension of the model fitted before reduction" },
  order_in_band: { label: "reduced model order", unit: "", definition: "the state dimension kept by the balanced reduction (the Hankel singular values that matter)" },
  hankel_singular_values: { label: "Hankel singular values", unit: "", definition: "how much each state of the balanced model contributes; small ones are cut" },
  operating_angle_deg: { label: "operating angle", unit: "°", definition: "the angle the model was identified around" },
  operating_voltage_v: { label: "operating voltage", unit: "V", definition: "the motor voltage that holds the plate at the operating angle" },
  vibration_v: { label: "vibration amplitude", unit: "V", definition: "the small dither voltage added during identification to keep the plate moving past friction" },
  fit_pct: { label: "model fit", unit: "%", definition: "how much of the measured response the identified model reproduces (100 % = exactly)" },
  fr_max_deg_vs_fra: { label: "largest phase error vs FRA", unit: "°", definition: "the largest difference between the model's phase and the phase a frequency-response analysis measured" },
  fr_max_db_vs_truth: { label: "largest gain error vs truth", unit: "dB", definition: "the model's largest gain difference from the simulator's own linearisation (a labelled comparison)" },
  fr_max_deg_vs_truth: { label: "largest phase error vs truth", unit: "°", definition: "the model's largest phase difference from the simulator's own linearisation (a labelled comparison)" },
  residual_ccf_ok: { label: "residuals independent of input", unit: "", definition: "whether the residuals' cross-correlation with the input stays inside the 99 % band" },
  residual_acf_outside: { label: "ACF lags outside", unit: "", definition: "lags of the residuals' autocorrelation outside the 99 % band" },
  residual_ccf_outside: { label: "CCF lags outside", unit: "", definition: "lags of the residuals' cross-correlation with the input outside the 99 % band" },
  residual_note: { label: "note on the residuals", unit: "", definition: "why the residuals are not white, when they are not" },
  truth: { label: "simulator truth", unit: "", definition: "the simulated unit's true values, for a labelled comparison only" },
  serial: { label: "serial", unit: "", definition: "the unit's serial number, as registered" },
  validation: { label: "validation", unit: "", definition: "the model checked on data it was not fitted on: fit, frequency-response errors, residual tests" },
  offset_deg: { label: "reference offset from dead-zone", unit: "°", definition: "how far from the dead-zone position the reference of the limit-cycle case sits" },
  compensation: { label: "dead-zone compensation", unit: "", definition: "how the law adds the edge voltage: none, hard (a step at the edge) or soft (a ramp)" },
  predicted: { label: "predicted limit cycles", unit: "", definition: "the oscillations the describing-function analysis predicts (amplitude, frequency, stability)" },
  simulated: { label: "simulated oscillation", unit: "", definition: "the oscillation the closed loop showed on the simulator" },
  comparison: { label: "prediction vs simulation", unit: "", definition: "the predicted amplitude and frequency over the simulated ones" },
  diagnostics: { label: "diagnostics", unit: "", definition: "how near the true dead-zone position the loop spent its time, and the estimate it used" },
  loop_stable: { label: "closed loop stable", unit: "", definition: "whether the linear part's closed loop is stable (the analysis needs it)" },
  stable: { label: "stable cycle", unit: "", definition: "whether the predicted limit cycle is stable (it persists) or unstable (it dies out or grows)" },
  frequency_rad_s: { label: "frequency", unit: "rad/s", definition: "the oscillation's angular frequency" },
  half_peak_to_peak_deg: { label: "half peak-to-peak", unit: "°", definition: "half the distance between the oscillation's highest and lowest angle" },
  mean_deg: { label: "mean angle", unit: "°", definition: "the oscillation's mean angle" },
  rms_deg: { label: "RMS deviation", unit: "°", definition: "root-mean-square deviation of the angle from its mean" },
  min_deg: { label: "lowest angle", unit: "°", definition: "the lowest angle the plate reached while oscillating" },
  max_deg: { label: "highest angle", unit: "°", definition: "the highest angle the plate reached while oscillating" },
  start_deg: { label: "start angle", unit: "°", definition: "the angle the simulated case started from" },
  amplitude_ratio: { label: "amplitude ratio", unit: "", definition: "the predicted amplitude over the simulated one (1: exact)" },
  frequency_ratio: { label: "frequency ratio", unit: "", definition: "the predicted frequency over the simulated one (1: exact)" },
  fundamental_power_fraction: { label: "power at the fundamental", unit: "", definition: "the fraction of the oscillation's power at its fundamental frequency (near 1: nearly sinusoidal, the describing function's assumption)" },
  near_band_deg: { label: "near band", unit: "°", definition: "the half-width of the band around the true dead-zone position counted as near it" },
  time_near_true_dzpos_fraction: { label: "time near the dead-zone", unit: "", definition: "the fraction of the time the angle spent within the near band of the true dead-zone position" },
  true_dzpos_deg: { label: "true dead-zone position", unit: "°", definition: "the simulated unit's true dead-zone position (a labelled comparison)" },
  estimate_dzpos_deg: { label: "dead-zone position used", unit: "°", definition: "the dead-zone position the law switched at" },
  describing: { label: "describing function", unit: "", definition: "the dead-zone nonlinearity's describing function N(A) the analysis used" },
  unit: { label: "unit", unit: "", definition: "the unit the run was on" },
  case: { label: "case", unit: "", definition: "the limit-cycle case: reference offset, compensation, controller" },
  K_u: { label: "K_u, gain above", unit: "°/V", definition: "degrees of plate travel per volt beyond b_u (above the dead-zone), as the calibration measured it" },
  K_l: { label: "K_l, gain below", unit: "°/V", definition: "degrees of plate travel per volt beyond b_l (below the dead-zone), as the calibration measured it" },
  K_deg_per_v: { label: "gain", unit: "°/V", definition: "degrees of plate travel per volt beyond this side's edge voltage" },
  error_K_pct: { label: "gain error vs truth", unit: "%", definition: "the measured gain's error against the simulator's true one (a labelled comparison)" },
  // --- parameter-set content leaves (SPEC §7) ---
  primary_deg_per_v: { label: "primary sensor gain", unit: "°/V", definition: "degrees per volt of the primary position sensor" },
  primary_offset_deg: { label: "primary sensor offset", unit: "°", definition: "the primary sensor's angle at 0 V" },
  redundant_deg_per_v: { label: "redundant sensor gain", unit: "°/V", definition: "degrees per volt of the redundant position sensor (opposite slope)" },
  redundant_offset_deg: { label: "redundant sensor offset", unit: "°", definition: "the redundant sensor's angle at 0 V" },
  lower_stop_deg: { label: "lower mechanical stop", unit: "°", definition: "the angle of the closed stop" },
  upper_stop_deg: { label: "upper mechanical stop", unit: "°", definition: "the angle of the fully open stop" },
  overlap_band_deg: { label: "overlap band half-width", unit: "°", definition: "half-width of the band around limp-home where both springs act" },
  guard_band_deg: { label: "guard band", unit: "°", definition: "references closer than this to the dead-zone position are moved out of it" },
  A: { label: "A (state matrix)", unit: "", definition: "the discrete model's state transition matrix x[k+1] = A x[k] + B u[k]" },
  B: { label: "B (input matrix)", unit: "", definition: "how the motor voltage enters the discrete model's state" },
  C: { label: "C (output matrix)", unit: "", definition: "how the state makes the measured angle y = C x + D u" },
  D: { label: "D (feed-through)", unit: "", definition: "the voltage's direct effect on the angle (0 for the plate)" },
  bode_max_error_db: { label: "largest Bode gain error", unit: "dB", definition: "the largest gain difference between model and measured frequency response" },
  residual_whiteness_ok: { label: "residuals white", unit: "", definition: "whether the model's residuals pass the whiteness test" },
  weights: { label: "LQG weights", unit: "", definition: "the design's weights: Q1, Q12, Q2 and q for the controller, R1, R12, R2 for the observer, α the prescribed degree of stability" },
  Q1: { label: "Q1, state weights", unit: "", definition: "the LQ controller's weights on the states (diagonal)" },
  Q12: { label: "Q12, cross weights", unit: "", definition: "the LQ controller's state–input cross weights" },
  Q2: { label: "Q2, input weight", unit: "", definition: "the LQ controller's weight on the motor voltage" },
  q: { label: "q, weight direction", unit: "", definition: "the extra weight term q·qᵀ added to the state or noise weights" },
  R1: { label: "R1, process noise", unit: "", definition: "the Kalman observer's process-noise covariance (diagonal)" },
  R12: { label: "R12, cross covariance", unit: "", definition: "the Kalman observer's process–measurement noise cross covariance" },
  R2: { label: "R2, measurement noise", unit: "", definition: "the Kalman observer's measurement-noise variance" },
  alpha: { label: "α, degree of stability", unit: "", definition: "the prescribed degree of stability: the closed-loop poles lie inside a circle of radius 1/α" },
  state_feedback_gain: { label: "state feedback gain L", unit: "", definition: "u = −L x̂: the LQ controller's gain on the estimated state" },
  observer_gain: { label: "observer gain K", unit: "", definition: "the Kalman observer's gain on the measurement error" },
  integral_gain: { label: "integral gain", unit: "", definition: "the gain on the integrated control error (removes steady-state error)" },
  closed_loop_poles: { label: "closed-loop poles", unit: "", definition: "the eigenvalues of A − B L in the z-plane; inside the unit circle is stable" },
  observer_poles: { label: "observer poles", unit: "", definition: "the eigenvalues of the observer's error dynamics in the z-plane" },
  softening_v: { label: "soft compensation width", unit: "V", definition: "the voltage over which soft compensation ramps the edge voltage in" },
  soften_samples: { label: "soften samples", unit: "", definition: "ticks over which the compensation is phased in after a region switch" },
  overlap_fix: { label: "overlap fix", unit: "", definition: "special handling of the overlapping-spring band near limp-home" },
  enabled: { label: "enabled", unit: "", definition: "whether this part of the law is on" },
  band_deg: { label: "band", unit: "°", definition: "the half-width of the band the overlap fix acts in" },
  gain_scale: { label: "gain scale", unit: "", definition: "the factor the overlap fix scales the gains by inside its band" },
  saturation_v: { label: "voltage saturation", unit: "V", definition: "the largest motor voltage the law commands" },
  preset: { label: "preset", unit: "", definition: "a named controller built from the set's own sections: thesis, tuned or tuned-current" },
  design: { label: "design", unit: "", definition: "the design's weights the preset used" },
  settings: { label: "settings", unit: "", definition: "the preset's settings" },
  gains: { label: "gains", unit: "", definition: "the gains the design computed" },
  bounds: { label: "bounds", unit: "", definition: "the limits the estimates are kept within" },
  b_l_min_v: { label: "lowest b_l", unit: "V", definition: "the closing edge estimate is kept above this" },
  b_u_max_v: { label: "highest b_u", unit: "V", definition: "the opening edge estimate is kept below this" },
  inertia_kgm2: { label: "inertia", unit: "kg·m²", definition: "the plate's and motor's moment of inertia" },
  torque_constant_nm_per_a: { label: "torque constant", unit: "N·m/A", definition: "motor torque per ampere" },
  resistance_ohm: { label: "armature resistance", unit: "Ω", definition: "the motor's resistance as measured (at the measurement's temperature)" },
  resistance_tempco_per_k: { label: "resistance temperature coefficient", unit: "1/K", definition: "the relative rise of resistance per kelvin (+0.39 %/K for copper)" },
  inductance_h: { label: "inductance", unit: "H", definition: "the motor's armature inductance" },
  damping_above_nms: { label: "damping above", unit: "N·m·s", definition: "viscous damping above the dead-zone" },
  damping_below_nms: { label: "damping below", unit: "N·m·s", definition: "viscous damping below the dead-zone" },
  friction_above_v: { label: "friction above", unit: "V", definition: "the Coulomb friction above the dead-zone, as an equivalent voltage" },
  friction_below_v: { label: "friction below", unit: "V", definition: "the Coulomb friction below the dead-zone, as an equivalent voltage" },
  current_measured: { label: "current measured", unit: "", definition: "whether the driver measures the motor current (the current-feedback law needs it)" },
  current_noise_a: { label: "current noise", unit: "A", definition: "the standard deviation of the current measurement" },
  steps: { label: "steps", unit: "", definition: "the battery's steps with their SPEC §2 figures" },
  failed_items: { label: "failing items", unit: "", definition: "the SPEC §2 items the battery's steps missed" },
  ok: { label: "pass", unit: "", definition: "whether the step met every SPEC §2 limit" },
  overshoot_percent: { label: "overshoot", unit: "%", definition: "largest excursion beyond the target, in % of the step size" },
  note: { label: "note", unit: "", definition: "a remark stored with the evidence" },
  source: { label: "source", unit: "", definition: "where the values came from" },
};

/** Parameter-set content fields (SPEC §7) whose leaf name alone is ambiguous, by section path. */
export const CONTENT_TERMS: Record<string, Term> = {
  sensor_calibration: { label: "sensor calibration", unit: "", definition: "how each position sensor's voltage maps to the plate angle (angle = gain · voltage + offset), and the stops" },
  "sensor_calibration.limp_home_deg": { label: "limp-home reading", unit: "°", definition: "the angle the calibrated primary sensor reads at limp-home" },
  dead_zone: { label: "dead-zone", unit: "", definition: "the limp-home region where neither spring is overcome: its edge voltages b_l, b_u and position" },
  "dead_zone.limp_home_deg": { label: "dead-zone position", unit: "°", definition: "the limp-home angle the law switches its above and below controllers at" },
  plant_models: { label: "plant models", unit: "", definition: "the identified discrete state-space models above and below the dead-zone" },
  physical_model: { label: "physical model", unit: "", definition: "the motor and plate parameters the tuned laws' feed-forward inverts and their LQG is designed on" },
  "controller.compensation.mode": { label: "compensation mode", unit: "", definition: "how the law adds the dead-zone edge voltage: none, hard (a step) or soft (a ramp over softening_v)" },
  "controller.overlap_fix.enabled": { label: "overlap fix on", unit: "", definition: "whether the law treats the overlapping-spring band near limp-home specially" },
  adaptation: { label: "dead-zone adaptation", unit: "", definition: "the online estimator of b_l, b_u and the position, its gains, bounds and initial values" },
  "adaptation.gains": { label: "estimator gains", unit: "", definition: "how fast each estimate moves per unit of error" },
  "adaptation.initial": { label: "initial estimates", unit: "", definition: "the estimates the adaptation starts from when the law is installed" },
  "adaptation.bounds": { label: "estimate bounds", unit: "", definition: "the limits the estimates are kept within" },
  evidence: { label: "evidence", unit: "", definition: "what the set was scored on (battery, identification, limit-cycle analysis); not a parameter" },
  "evidence.battery": { label: "step battery", unit: "", definition: "the SPEC §3 battery run on this set's law: each step's SPEC §2 figures" },
  "evidence.limit_cycle": { label: "limit-cycle analysis", unit: "", definition: "the describing-function prediction and the simulated oscillation near the dead-zone" },
  "evidence.identification": { label: "identification", unit: "", definition: "the identification's friction figures and seed" },
  "evidence.step": { label: "closed-loop step", unit: "", definition: "a step job's SPEC §2 figures" },
};

/** The entry for a name if the glossary has one (a content path's last named part counts). */
export function findTerm(name: string): Term | undefined {
  if (GLOSSARY[name]) return GLOSSARY[name];
  const parts = name.split(".").map((p) => p.replace(/\[\d+\]$/, "")).filter((p) => p && !/^\d+$/.test(p));
  for (let i = parts.length - 1; i >= 0; i--) {
    const t = CONTENT_TERMS[parts.slice(0, i + 1).join(".")] ?? GLOSSARY[parts[i]];
    if (t) return t;
  }
  return undefined;
}

/** The entry for a field name (throws for a name the glossary lacks: a missing definition is a bug). */
export function term(name: string): Term {
  const t = GLOSSARY[name];
  if (!t) throw new Error(`the glossary has no entry for ${name}`);
  return t;
}

/** "sensor 1 (primary) [°]" */
export function labelWithUnit(name: string): string {
  const t = term(name);
  return t.unit ? `${t.label} [${t.unit}]` : t.label;
}

/** The tooltip text: "sensor 1 (primary) [°]: plate angle from …". */
export function definitionOf(name: string): string {
  return `${labelWithUnit(name)}: ${term(name).definition}`;
}

/** The battery table's metric columns, in SPEC §2's order. */
export const BATTERY_METRICS = ["delay_ms", "step_time_ms", "overshoot_pct", "settling_ms", "ss_error_pct"] as const;

/** The loop-health values the live view shows. */
export const HEALTH_VALUES = ["period_s", "lateness_p50_s", "lateness_p99_s", "lateness_max_s", "overruns", "compute_max_s", "ticks", "watchdog_trips"] as const;

/** The review page's evidence figures. */
export const EVIDENCE_VALUES = ["battery_passed", "fit_percent", "fr_max_db_vs_fra", "residual_acf_ok", "gain_margin_db", "phase_margin_deg", "amplitude_deg", "temperature_c"] as const;

/** The tooltip of a content path: the path itself, then its (nearest) definition. */
export function pathDefinition(path: string): string | null {
  const t = findTerm(path);
  return t ? `${path}: ${t.definition}` : null;
}

/** Plot legend texts and the glossary name that defines them (first match wins). */
const LEGEND_TERMS: [RegExp, string][] = [
  [/^(time|t \[s\]|t:)/i, "t_s"],
  [/^reference/, "reference_deg"],
  [/^sensor 1/, "sensor1_deg"],
  [/^sensor 2/, "sensor2_deg"],
  [/^(commanded )?voltage/, "voltage_v"],
  [/^true /, "plot_truth"],
  [/^b_u/, "b_u_v"],
  [/^b_l/, "b_l_v"],
  [/^(dead-zone )?position/, "dzpos_deg"],
  [/^limp-home/, "limp_home_deg"],
  [/^rising/, "plot_rising"],
  [/^falling/, "plot_falling"],
  [/^model \(simulated\)/, "plot_simulated"],
  [/^model/, "plot_model"],
  [/^FRA/, "plot_fra"],
  [/^measured/, "plot_measured"],
  [/^[+−-]99 %/, "plot_confidence"],
  [/^(ACF|CCF)/, "plot_correlation"],
  [/^lag/, "plot_lag"],
  [/^ω \[/, "omega_rad_s"],
  [/^ω < 0/, "plot_mirror"],
  [/^\|G\|/, "gain_db"],
  [/^∠G/, "phase_deg"],
  [/^\|L\|/, "plot_loop_gain"],
  [/^\|S\|/, "plot_sensitivity"],
  [/^\|T\|/, "plot_complementary"],
  [/^∠L/, "plot_loop_phase"],
  [/^L\(e\^|^G\(e\^/, "plot_nyquist"],
  [/^L /, "plot_previous"],
  [/^unit circle/, "plot_unit_circle"],
  [/^−1\/N/, "plot_minus_inverse_n"],
  [/^−1$/, "plot_critical"],
  [/limit cycle$/, "plot_limit_cycle"],
  [/^(lower|upper)$/, "plot_envelope"],
  [/^angle/, "sensor1_deg"],
];

/** The tooltip of a plot legend entry by its text, or null when the glossary has none. */
export function legendDefinition(text: string): string | null {
  const hit = LEGEND_TERMS.find(([re]) => re.test(text.trim()));
  return hit ? definitionOf(hit[1]) : null;
}
