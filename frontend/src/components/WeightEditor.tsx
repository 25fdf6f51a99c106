/** The Design page's editor of the LQG weights per region (see lib/weights.ts). */
import { ErrorNote } from "./ui";
import { REGIONS, setField, type FieldErrors, type Region, type WeightsForm } from "../lib/weights";

type Part = "controller" | "observer";

const ROWS: Record<Part, { name: string; label: string; title: string }[]> = {
  controller: [
    { name: "Q1", label: "Q1 (diag)", title: "state weight: the diagonal, one entry per state of [x; x_i] (≥ 0)" },
    { name: "Q12", label: "Q12", title: "cross weight between state and input" },
    { name: "q", label: "q", title: "orthogonal direction of eq. 6.14: Q1 + α·q·qᵀ" },
  ],
  observer: [
    { name: "R1", label: "R1 (diag)", title: "process-noise covariance: the diagonal, one entry per state of [x; x_e] (≥ 0)" },
    { name: "R12", label: "R12", title: "cross covariance between process and measurement noise" },
    { name: "q", label: "q", title: "orthogonal direction: R1 + α·q·qᵀ" },
  ],
};
const SCALARS: Record<Part, { name: string; label: string; title: string }[]> = {
  controller: [
    { name: "Q2", label: "Q2", title: "input weight [1/V²] (> 0)" },
    { name: "alpha", label: "α", title: "weight on q·qᵀ (≥ 0)" },
  ],
  observer: [
    { name: "R2", label: "R2", title: "measurement-noise covariance [deg²] (> 0)" },
    { name: "alpha", label: "α", title: "weight on q·qᵀ (≥ 0)" },
  ],
};
const EXTRA: Record<Part, string> = { controller: "x_i", observer: "x_e" };

function Group({ form, region, part, errors, onChange }: {
  form: WeightsForm;
  region: Region;
  part: Part;
  errors: FieldErrors;
  onChange(f: WeightsForm): void;
}) {
  const group = form[region][part] as unknown as Record<string, string | string[]>;
  const width = Math.max(...ROWS[part].map((r) => (group[r.name] as string[]).length));
  const id = (path: string) => `weight-${path.replace(/\./g, "-")}`;
  return (
    <fieldset className="weights-group">
      <legend>{part === "controller" ? "controller (LQ)" : "observer (Kalman)"}</legend>
      <table className="weights-table">
        <thead>
          <tr>
            <th />
            {Array.from({ length: width }, (_, i) => (
              <th key={i}>{i === width - 1 ? EXTRA[part] : `x${i + 1}`}</th>
            ))}
          </tr>
        </thead>
        <tbody>
          {ROWS[part].flatMap((row) => {
            const base = `${region}.${part}.${row.name}`;
            const entries = group[row.name] as string[];
            const messages = [errors[base], ...entries.map((_, i) => errors[`${base}.${i}`])].filter(Boolean);
            const out = [
              <tr key={base}>
                <th title={row.title}>{row.label}</th>
                {entries.map((v, i) => {
                  const path = `${base}.${i}`;
                  return (
                    <td key={i}>
                      <input
                        value={v}
                        inputMode="decimal"
                        aria-label={`${region} ${row.label} ${i + 1}`}
                        aria-invalid={Boolean(errors[path] || errors[base])}
                        className={errors[path] || errors[base] ? "invalid" : undefined}
                        onChange={(e) => onChange(setField(form, path, e.target.value))}
                        data-testid={id(path)}
                      />
                    </td>
                  );
                })}
              </tr>,
            ];
            if (messages.length) {
              out.push(
                <tr key={`${base}-error`}>
                  <td />
                  <td colSpan={width}>
                    <ErrorNote error={messages.join("; ")} testId={`${id(base)}-error`} />
                  </td>
                </tr>,
              );
            }
            return out;
          })}
        </tbody>
      </table>
      <div className="row wrap weights-scalars">
        {SCALARS[part].map((s) => {
          const path = `${region}.${part}.${s.name}`;
          return (
            <label key={s.name} title={s.title} className="inline">
              {s.label}
              <input
                value={group[s.name] as string}
                inputMode="decimal"
                aria-invalid={Boolean(errors[path])}
                className={errors[path] ? "invalid" : undefined}
                onChange={(e) => onChange(setField(form, path, e.target.value))}
                data-testid={id(path)}
              />
              <ErrorNote error={errors[path]} testId={`${id(path)}-error`} />
            </label>
          );
        })}
      </div>
    </fieldset>
  );
}

/** Both regions' weights; `apiErrors` are the server's messages about a region. */
export function WeightEditor({ form, onChange, errors, apiErrors, orders }: {
  form: WeightsForm;
  onChange(f: WeightsForm): void;
  errors: FieldErrors;
  apiErrors: Partial<Record<Region, string>>;
  orders: Partial<Record<Region, number>>;
}) {
  return (
    <div className="grid2 weights" data-testid="weight-editor">
      {REGIONS.map((region) => (
        <div key={region} className="weights-region" data-testid={`weights-${region}`}>
          <h3>
            {region} the dead-zone
            <span className="muted small">
              {orders[region] !== undefined ? ` — model order ${orders[region]}, ${orders[region]! + 1} entries per vector` : " — model order unknown (pick an identification run)"}
            </span>
          </h3>
          <ErrorNote error={apiErrors[region]} testId={`weights-${region}-api-error`} />
          <Group form={form} region={region} part="controller" errors={errors} onChange={onChange} />
          <Group form={form} region={region} part="observer" errors={errors} onChange={onChange} />
        </div>
      ))}
    </div>
  );
}
