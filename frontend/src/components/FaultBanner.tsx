/**
 * The live view's fault banner: which faults latched and when, what each means and what to
 * do about it, the loop's recorded stall and its cause for an overrun or a watchdog trip,
 * and the reset (where the user's role allows it; the server decides).
 */
import { useState } from "react";
import { api, must, type UnitStatus } from "../api/client";
import { ErrorNote, RoleButton } from "./ui";

/** What each latched fault means (SPEC §6) and what the operator does about it. */
export const FAULTS: Record<string, { what: string; todo: string }> = {
  OVERRUN: {
    what: "the 1 ms loop missed more than 3 deadlines in a row (the machine was busy)",
    todo: "reduce the load on this machine (hide the 3D view, stop other jobs), then reset",
  },
  WATCHDOG: {
    what: "the loop's heartbeat stalled for more than 5 ms and the watchdog switched the motor off",
    todo: "as for an overrun: free the CPU, then reset; if it repeats, reconnect the unit",
  },
  EXCEPTION: { what: "the control law or the driver raised an error in the loop", todo: "read the message, fix the set or the connection, then reset" },
  DRIVER_FAULT: { what: "the driver reported a fault for longer than the debounce time", todo: "check the unit and its wiring, then reset" },
  PLAUSIBILITY: { what: "the two position sensors disagree by more than 5 % of the range", todo: "check both sensors and the sensor calibration, then reset" },
  SENSOR_RANGE: { what: "a position sensor reads outside its range", todo: "check the sensor supply and connector, then reset" },
  JAM: { what: "in closed loop the plate stayed more than 10 % away from the reference for over 1 s", todo: "check the plate moves freely (no obstruction), then reset" },
  BUS: { what: "the bus reported a CRC error, a counter jump or a timeout", todo: "check the CAN connection and termination, then reset" },
  LIMIT: { what: "a reference or a commanded voltage was beyond its limit", todo: "correct the reference or the set's limits, then reset" },
};

/** "OVERRUN" → "overrun", "DRIVER_FAULT" → "driver fault" */
export const faultName = (f: string) => f.toLowerCase().replace(/_/g, " ");

/** A wall-clock time as the station shows it: local time of day (static text: a ticking
 * "… s ago" would move the page below the banner every second). */
export function whenText(iso: string): string {
  const t = Date.parse(iso);
  return Number.isNaN(t) ? iso : new Date(t).toLocaleTimeString();
}

/** Whether the reported stall can be the latch's cause: recorded up to the latch (the server
 * picks that one; a later one only when none before it is left on record). */
export function stallIsCause(status: Pick<UnitStatus, "fault_at" | "last_stall_at">): boolean {
  if (!status.fault_at || !status.last_stall_at) return true;
  return Date.parse(status.last_stall_at) <= Date.parse(status.fault_at) + STALL_CAUSE_SLACK_MS;
}
/** the server's slack for a stall recorded just after the latch (STALL_CAUSE_SLACK_S) [ms] */
const STALL_CAUSE_SLACK_MS = 1000;

/** How the banner resets the fault (injectable for tests). */
export type ResetFault = (unitId: number) => Promise<UnitStatus>;
const apiReset: ResetFault = (unitId) =>
  must(api.POST("/api/units/{unit_id}/reset-fault", { params: { path: { unit_id: unitId } } }));

export function FaultBanner({ unitId, status, onChange, reset = apiReset }: {
  unitId: number;
  status: UnitStatus;
  onChange(s: UnitStatus): void;
  reset?: ResetFault;
}) {
  const [error, setError] = useState<string | null>(null);
  async function doReset() {
    try {
      onChange(await reset(unitId));
      setError(null);
    } catch (e) {
      setError((e as Error).message);
    }
  }
  const faults = status.faults ?? [];
  return (
    <div className="banner" role="alert" data-testid="fault-banner">
      <b>Fault latched: {faults.map(faultName).join(", ")}</b>
      {status.fault_at && <span data-testid="fault-when">at {whenText(status.fault_at)}</span>}
      {status.fault_message && <span data-testid="fault-message"> — {status.fault_message}</span>}
      <span className="muted"> (motor off; the springs hold the plate at limp-home)</span>
      <ul className="small" data-testid="fault-explained">
        {faults.map((f) => {
          const e = FAULTS[f];
          return (
            <li key={f}>
              <b>{faultName(f)}</b>: {e ? `${e.what}. What to do: ${e.todo}` : "a fault this dashboard does not know; see the server log, then reset"}
            </li>
          );
        })}
        {status.last_stall && (
          <li data-testid="fault-stall" className="one-line" title={status.last_stall}>
            {stallIsCause(status) ? "the cause, the loop's stall" : "the loop's latest recorded stall (after the latch: the one that latched it is no longer on record)"}
            {status.last_stall_at ? ` at ${whenText(status.last_stall_at)}` : ""}: {status.last_stall}
          </li>
        )}
        {status.responding === false && (
          <li data-testid="fault-not-responding">the unit's worker does not answer: a reset cannot reach it; disconnect and connect the unit (Units page)</li>
        )}
      </ul>
      <RoleButton action="run.create" onClick={doReset} data-testid="reset-fault">
        Reset fault
      </RoleButton>
      <ErrorNote error={error} testId="reset-error" />
    </div>
  );
}
