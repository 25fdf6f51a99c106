/**
 * The battery's result per group of steps (above, below, through the dead-zone): how many
 * of the group's steps met every SPEC §2 limit, as a pass/fail badge. A group passes when
 * all its steps do (the server's `groups_passed`).
 */
import { Defined } from "./Defined";

export interface GroupStep {
  group: string;
  pass: boolean;
}

export interface GroupRow {
  group: string;
  passed: number | null;
  total: number | null;
  pass: boolean;
}

/** SPEC §3's groups, in its order (others after them, as they come). */
const ORDER = ["above", "below", "through"];

/** Each group's count from the steps; a group the server judged without steps keeps its verdict. */
export function groupRows(groupsPassed: Record<string, unknown> | null | undefined, steps: GroupStep[]): GroupRow[] {
  const names = [...new Set([...Object.keys(groupsPassed ?? {}), ...steps.map((s) => s.group)])];
  names.sort((a, b) => (ORDER.indexOf(a) + 1 || 99) - (ORDER.indexOf(b) + 1 || 99));
  return names.map((group) => {
    const mine = steps.filter((s) => s.group === group);
    const passed = mine.filter((s) => s.pass).length;
    const verdict = groupsPassed?.[group];
    if (!mine.length) return { group, passed: null, total: null, pass: verdict === true };
    return { group, passed, total: mine.length, pass: typeof verdict === "boolean" ? verdict : passed === mine.length };
  });
}

export function BatteryGroups({ groupsPassed, steps }: { groupsPassed: Record<string, unknown> | null | undefined; steps: GroupStep[] }) {
  const rows = groupRows(groupsPassed, steps);
  if (!rows.length) return null;
  return (
    <table className="table compact groups" data-testid="battery-groups">
      <thead>
        <tr>
          <th><Defined name="group" /></th>
          <th><Defined name="group_steps_passed" /></th>
          <th><Defined name="groups_passed" /></th>
        </tr>
      </thead>
      <tbody>
        {rows.map((r) => (
          <tr key={r.group} className={r.pass ? "pass" : "fail"} data-testid={`group-${r.group}`}>
            <td>{r.group}</td>
            <td>{r.total === null ? "—" : `${r.passed}/${r.total}`}</td>
            <td><span className={`badge ${r.pass ? "pass" : "fail"}`}>{r.pass ? "pass" : "FAIL"}</span></td>
          </tr>
        ))}
      </tbody>
    </table>
  );
}
