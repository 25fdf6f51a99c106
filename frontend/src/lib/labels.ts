/** Human labels with units for the identifiers the API uses (a key's unit is its suffix). */
import { GLOSSARY } from "./glossary";

const NAMED: Record<string, string> = {
  b_u_v: "b_u, opening edge [V]",
  b_l_v: "b_l, closing edge [V]",
  dzpos_deg: "dead-zone position [°]",
  limp_home_deg: "limp-home [°]",
  overlap_band_deg: "overlap band half-width [°]",
  guard_band_deg: "guard band [°]",
  primary_deg_per_v: "primary sensor gain [°/V]",
  redundant_deg_per_v: "redundant sensor gain [°/V]",
  primary_offset_deg: "primary sensor offset [°]",
  redundant_offset_deg: "redundant sensor offset [°]",
  fr_max_db_vs_fra: "largest gain error vs FRA [dB]",
  fr_max_deg_vs_fra: "largest phase error vs FRA [°]",
  residual_acf_ok: "residuals white (99 %)",
  loop_stable: "closed loop stable",
  groups_passed: "groups passed",
  limit_cycle: "limit-cycle analysis",
  identification: "identification",
  calibration: "start-up calibration",
  adaptation: "dead-zone adaptation",
  design: "controller design",
  battery: "step battery",
  step: "step",
  commissioning: "commissioning",
  seed: "simulator seed",
  // one vocabulary for the sides of the dead-zone: above (opening, b_u) and below (closing, b_l)
  upper: "above (opening edge b_u)",
  lower: "below (closing edge b_l)",
  both: "above and below",
  source_run_id: "controller from run",
  identification_run_id: "identification run",
  parameter_set_id: "parameter set",
  K_u: "K_u, gain above [°/V]",
  K_l: "K_l, gain below [°/V]",
  gain_margin_db: "gain margin [dB]",
  phase_margin_deg: "phase margin [°]",
  fit_percent: "fit [%]",
  fit_pct: "fit [%]",
  overshoot_pct: "overshoot [%]",
  ss_error_pct: "steady-state error [%angle]",
};

const UNITS: [string, string][] = [
  ["_deg_per_v", "°/V"],
  ["_rad_s", "rad/s"],
  ["_deg_s", "°/s"],
  ["_percent", "%"],
  ["_pct", "%"],
  ["_deg", "°"],
  ["_ms", "ms"],
  ["_db", "dB"],
  ["_ohm", "Ω"],
  ["_hz", "Hz"],
  ["_v", "V"],
  ["_a", "A"],
  ["_s", "s"],
  ["_c", "°C"],
];

/** "initial_b_u_v" → "initial b_u, opening edge [V]"; "settling_ms" → "settling [ms]". */
export function labelOf(key: string): string {
  if (NAMED[key]) return NAMED[key];
  const t = Object.hasOwn(GLOSSARY, key) ? GLOSSARY[key] : undefined; // the glossary's label and unit
  if (t && !key.startsWith("plot_")) return t.unit ? `${t.label} [${t.unit}]` : t.label;
  for (const prefix of ["initial_", "error_"]) {
    if (key.startsWith(prefix) && NAMED[key.slice(prefix.length)]) return `${prefix.slice(0, -1)} ${NAMED[key.slice(prefix.length)]}`;
  }
  for (const [suffix, unit] of UNITS) {
    if (key.endsWith(suffix) && key.length > suffix.length) {
      return `${key.slice(0, -suffix.length).replace(/_/g, " ")} [${unit}]`;
    }
  }
  return key.replace(/_/g, " ");
}

/** A dotted content path as words: "dead_zone.b_u_v" → "dead zone › b_u, opening edge [V]". */
export function pathLabel(path: string): string {
  return path
    .split(".")
    .map((p) => {
      const m = /^(\w+)(\[\d+\])?$/.exec(p);
      return m ? `${labelOf(m[1])}${m[2] ?? ""}` : p;
    })
    .join(" › ");
}

/** Server text with its identifiers in words: "dead_zone: guard_band_deg" → "dead zone: guard band [°]". */
export function humanize(text: string): string {
  return text.replace(/\b[a-z][a-z0-9]*(?:_[a-z0-9]+)+\b/g, (id) => labelOf(id));
}
