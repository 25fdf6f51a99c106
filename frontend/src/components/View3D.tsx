import { useEffect, useState } from "react";
import { api, must } from "../api/client";
import { Card, ErrorNote } from "./ui";

type View3DInfo = { enabled: boolean; port?: number | null; reason?: string | null; unit_id?: number | null };

/** The viewer's address as this browser reaches it: the page's host, the viser port. */
export function viewerUrl(loc: { protocol: string; hostname: string }, port: number): string {
  const host = loc.hostname.includes(":") ? `[${loc.hostname}]` : loc.hostname;
  return `${loc.protocol === "https:" ? "https" : "http"}://${host}:${port}/`;
}

const SHOWN_KEY = "throttlelab.view3d";

/** The backend's viser 3D view of the throttle body, showing `unitId`, in an iframe. */
export function View3D({ unitId }: { unitId: number }) {
  const [info, setInfo] = useState<View3DInfo | null>(null);
  const [shown, setShown] = useState(() => localStorage.getItem(SHOWN_KEY) !== "off");
  const toggle = () => {
    localStorage.setItem(SHOWN_KEY, shown ? "off" : "on");
    setShown(!shown);
  };
  const [error, setError] = useState<string | null>(null);
  useEffect(() => {
    let stale = false;
    must(api.PUT("/api/viz/3d/unit", { body: { unit_id: unitId } }))
      .then((v) => !stale && (setInfo(v), setError(null)))
      .catch((e: Error) => !stale && setError(e.message));
    return () => {
      stale = true;
    };
  }, [unitId]);
  const src = info?.enabled && info.port ? viewerUrl(window.location, info.port) : null;
  return (
    <Card
      title="3D view"
      right={
        src ? (
          <span className="row tight">
            <a href={src} target="_blank" rel="noreferrer" className="small" data-testid="view3d-open">
              own window
            </a>
            <button className="ghost" onClick={toggle} data-testid="view3d-toggle">
              {shown ? "Hide" : "Show"}
            </button>
          </span>
        ) : null
      }
    >
      <ErrorNote error={error} />
      {src && !shown && (
        <p className="muted small" data-testid="view3d-hidden">
          Hidden. The view draws when the plate or the reference moves (and once a second besides); on a
          station without a graphics card each of those frames costs CPU the real-time loop may need.
        </p>
      )}
      {src && shown ? (
        <>
          <iframe className="view3d" src={src} title="3D view of the throttle body" data-testid="view3d" />
          <p className="muted small">
            Blue: the plate at the measured angle · amber ghost: the reference · green: limp-home. Drag to
            orbit, pinch or scroll to zoom.
          </p>
        </>
      ) : (
        info && !src && (
          <p className="muted" data-testid="view3d-off">
            The 3D view is off on this server: {info.reason ?? "not running"}.
          </p>
        )
      )}
    </Card>
  );
}
