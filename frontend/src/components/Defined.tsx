import type { ReactNode } from "react";
import { findTerm } from "../lib/glossary";

/** "label [unit]" of a term */
const withUnit = (label: string, unit: string) => (unit ? `${label} [${unit}]` : label);

/**
 * A label whose definition (from the glossary) shows as a tooltip; the label by default. A
 * content path ("dead_zone.b_u_v") takes its last named part's entry.
 */
export function Defined({ name, children }: { name: string; children?: ReactNode }) {
  const t = findTerm(name);
  if (!t) throw new Error(`the glossary has no entry for ${name}`);
  const label = withUnit(t.label, t.unit);
  return (
    <span className="defined" title={`${label}: ${t.definition}`} data-term={name}>
      {children ?? label}
    </span>
  );
}
