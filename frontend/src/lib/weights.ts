/**
 * The Design page's weight editor: the LQG weights per region as form text, prefilled from
 * a preset (or a previous design run), checked against the models' order, and converted
 * to the design job's `inputs.weights` ({"above": {"controller": {...}, "observer": {...}}}).
 *
 * Controller weights act on the integrator-extended state [x; x_i] and observer weights on
 * the disturbance-extended state [x; x_e]: both have n + 1 entries for a model of order n.
 * Q1 and R1 are edited as their diagonal (the job takes a flat vector as the diagonal).
 */
import { checkNumber, checkWeight, type Checked } from "./validate";

export const REGIONS = ["above", "below"] as const;
export type Region = (typeof REGIONS)[number];

export interface ControllerForm { Q1: string[]; Q2: string; Q12: string[]; q: string[]; alpha: string }
export interface ObserverForm { R1: string[]; R2: string; R12: string[]; q: string[]; alpha: string }
export interface RegionForm { controller: ControllerForm; observer: ObserverForm }
export type WeightsForm = Record<Region, RegionForm>;

export interface ControllerJson { Q1: number[]; Q2: number; Q12: number[]; q: number[]; alpha: number }
export interface ObserverJson { R1: number[]; R2: number; R12: number[]; q: number[]; alpha: number }
export interface RegionJson { controller: ControllerJson; observer: ObserverJson }
export type WeightsJson = Record<Region, RegionJson>;

/** Field errors keyed by path: "above.controller.Q1.2" (an entry) or "above.controller.Q1" (the vector). */
export type FieldErrors = Record<string, string>;

const text = (v: number) => String(Number(v.toPrecision(12)));

function isNumArray(v: unknown): v is number[] {
  return Array.isArray(v) && v.every((x) => typeof x === "number");
}

/** A weight matrix or vector as its diagonal text: flat vectors as is, square matrices must be diagonal. */
function diagonal(v: unknown, where: string): Checked<string[]> {
  if (isNumArray(v)) return { ok: true, value: v.map(text) };
  if (Array.isArray(v) && v.every((r) => isNumArray(r) && r.length === v.length)) {
    const rows = v as number[][];
    for (let i = 0; i < rows.length; i++) {
      for (let j = 0; j < rows.length; j++) {
        if (i !== j && rows[i][j] !== 0) {
          return { ok: false, error: `${where} is not diagonal (entry [${i}][${j}] = ${rows[i][j]}); the editor edits diagonals only` };
        }
      }
    }
    return { ok: true, value: rows.map((r, i) => text(r[i])) };
  }
  return { ok: false, error: `${where} must be a vector or a square matrix` };
}

/** A vector, or a column [[a], [b], …]; absent means zeros of `n`. */
function vector(v: unknown, where: string, n: number): Checked<string[]> {
  if (v == null) return { ok: true, value: new Array(n).fill("0") };
  if (isNumArray(v)) return { ok: true, value: v.map(text) };
  if (Array.isArray(v) && v.every((r) => isNumArray(r) && r.length === 1)) {
    return { ok: true, value: (v as number[][]).map((r) => text(r[0])) };
  }
  return { ok: false, error: `${where} must be a vector` };
}

/** A scalar, or [[x]]. */
function scalar(v: unknown, where: string, fallback?: number): Checked<string> {
  if (v == null && fallback !== undefined) return { ok: true, value: text(fallback) };
  if (typeof v === "number") return { ok: true, value: text(v) };
  if (Array.isArray(v) && v.length === 1) {
    const r = v[0];
    if (typeof r === "number") return { ok: true, value: text(r) };
    if (isNumArray(r) && r.length === 1) return { ok: true, value: text(r[0]) };
  }
  return { ok: false, error: `${where} must be a number` };
}

function obj(v: unknown): Record<string, unknown> {
  return v && typeof v === "object" && !Array.isArray(v) ? (v as Record<string, unknown>) : {};
}

/** One region's form from weights as the job takes or returns them (full matrices or diagonals). */
export function regionFormFrom(weights: unknown, region: string): Checked<RegionForm> {
  const c = obj(obj(weights).controller);
  const o = obj(obj(weights).observer);
  if (!("Q1" in c) || !("R1" in o)) return { ok: false, error: `${region}: weights lack controller.Q1 or observer.R1` };
  const Q1 = diagonal(c.Q1, `${region} Q1`);
  if (!Q1.ok) return Q1;
  const R1 = diagonal(o.R1, `${region} R1`);
  if (!R1.ok) return R1;
  const parts = {
    Q2: scalar(c.Q2, `${region} Q2`),
    Q12: vector(c.Q12, `${region} Q12`, Q1.value.length),
    cq: vector(c.q, `${region} controller q`, Q1.value.length),
    ca: scalar(c.alpha, `${region} controller α`, 0),
    R2: scalar(o.R2, `${region} R2`),
    R12: vector(o.R12, `${region} R12`, R1.value.length),
    oq: vector(o.q, `${region} observer q`, R1.value.length),
    oa: scalar(o.alpha, `${region} observer α`, 0),
  };
  for (const p of Object.values(parts)) if (!p.ok) return p;
  const v = <T,>(c: Checked<T>) => (c as { ok: true; value: T }).value;
  return {
    ok: true,
    value: {
      controller: { Q1: Q1.value, Q2: v(parts.Q2), Q12: v(parts.Q12), q: v(parts.cq), alpha: v(parts.ca) },
      observer: { R1: R1.value, R2: v(parts.R2), R12: v(parts.R12), q: v(parts.oq), alpha: v(parts.oa) },
    },
  };
}

/** The whole form from per-region weights (a preset, or a design run's result.controller). */
export function formFrom(weights: Record<string, unknown>): Checked<WeightsForm> {
  const out: Partial<WeightsForm> = {};
  for (const region of REGIONS) {
    const r = regionFormFrom(weights[region], region);
    if (!r.ok) return r;
    out[region] = r.value;
  }
  return { ok: true, value: out as WeightsForm };
}

/** The weights a done design run used, per region (result.controller[region].weights). */
export function runWeights(result: unknown): Record<string, unknown> | null {
  const controller = obj(obj(result).controller);
  const out: Record<string, unknown> = {};
  for (const region of REGIONS) {
    const w = obj(controller[region]).weights;
    if (!w) return null;
    out[region] = w;
  }
  return out;
}

/** A copy of the form with one field set: `path` as in FieldErrors. */
export function setField(form: WeightsForm, path: string, value: string): WeightsForm {
  const [region, part, name, index] = path.split(".");
  const next = structuredClone(form) as unknown as Record<string, Record<string, Record<string, string | string[]>>>;
  const group = next[region][part];
  if (index === undefined) group[name] = value;
  else (group[name] as string[])[Number(index)] = value;
  return next as unknown as WeightsForm;
}

const EXTENDED = { controller: "the integrator", observer: "the disturbance state" } as const;

/**
 * Check the form against the models' order n per region (vectors need n + 1 entries) and
 * build the job's `inputs.weights`: numbers everywhere, Q1 and R1 diagonals ≥ 0, α ≥ 0,
 * Q2 > 0 and R2 > 0.
 */
export function checkWeightsForm(
  form: WeightsForm,
  order: Partial<Record<Region, number>>,
): { ok: true; value: WeightsJson } | { ok: false; errors: FieldErrors } {
  const errors: FieldErrors = {};
  const value: Partial<WeightsJson> = {};
  for (const region of REGIONS) {
    const n = order[region];
    const groups = {} as Record<"controller" | "observer", Record<string, number | number[]>>;
    for (const part of ["controller", "observer"] as const) {
      const f = form[region][part] as unknown as Record<string, string | string[]>;
      const [w1, w2, w12] = part === "controller" ? ["Q1", "Q2", "Q12"] : ["R1", "R2", "R12"];
      const g: Record<string, number | number[]> = {};
      for (const name of [w1, w12, "q"]) {
        const entries = f[name] as string[];
        const label = name === "q" ? `${part} q` : name;
        const key = `${region}.${part}.${name}`;
        if (n !== undefined && entries.length !== n + 1) {
          errors[key] = `${label} has ${entries.length} entries; the ${region} model has ${n} states + ${EXTENDED[part]} = ${n + 1}`;
        }
        const nums: number[] = [];
        entries.forEach((t, i) => {
          const what = `${label}[${i + 1}]`;
          const c = name === w1 ? checkWeight(t, what, false) : checkNumber(t, what);
          if (c.ok) nums.push(c.value);
          else errors[`${key}.${i}`] = c.error;
        });
        g[name] = nums;
      }
      const strict = checkWeight(f[w2] as string, w2, true);
      if (strict.ok) g[w2] = strict.value;
      else errors[`${region}.${part}.${w2}`] = strict.error;
      const alpha = checkWeight(f.alpha as string, `${part} α`, false);
      if (alpha.ok) g.alpha = alpha.value;
      else errors[`${region}.${part}.alpha`] = alpha.error;
      groups[part] = g;
    }
    value[region] = groups as unknown as RegionJson;
  }
  if (Object.keys(errors).length) return { ok: false, errors };
  return { ok: true, value: value as WeightsJson };
}

/** The model order per region of an identification run's result (plant_models[region].A). */
export function modelOrders(result: unknown): Partial<Record<Region, number>> {
  const models = obj(obj(result).plant_models);
  const out: Partial<Record<Region, number>> = {};
  for (const region of REGIONS) {
    const A = obj(models[region]).A;
    if (Array.isArray(A)) out[region] = A.length;
  }
  return out;
}

/**
 * Which region an API error is about: the job's validation names `inputs.weights.above…`,
 * a failed design says "below: …". Null when it names neither.
 */
export function errorRegion(message: string): Region | null {
  const field = /inputs\.weights\.(above|below)\b/.exec(message);
  if (field) return field[1] as Region;
  const lead = /^(?:\d{3}\s+)?(?:[\w.]*:\s*)?(above|below):/.exec(message.trim());
  return lead ? (lead[1] as Region) : null;
}
