/**
 * What this server offers, read from its /openapi.json at run time, so pages for
 * endpoints that are still being added show "not available on this server" instead of
 * failing (or showing invented data).
 */
import { useEffect, useState } from "react";

export interface OpenApi {
  paths: Record<string, Record<string, { summary?: string; requestBody?: unknown }>>;
  components?: { schemas?: Record<string, unknown> };
}

let cached: Promise<OpenApi> | null = null;

export function loadOpenApi(): Promise<OpenApi> {
  if (!cached) {
    cached = fetch("/openapi.json").then((r) => {
      if (!r.ok) throw new Error(`openapi.json: ${r.status}`);
      return r.json() as Promise<OpenApi>;
    });
    cached.catch(() => {
      cached = null;
    });
  }
  return cached;
}

export function useOpenApi(): { spec: OpenApi | null; error: string | null } {
  const [spec, setSpec] = useState<OpenApi | null>(null);
  const [error, setError] = useState<string | null>(null);
  useEffect(() => {
    loadOpenApi().then(setSpec, (e: Error) => setError(e.message));
  }, []);
  return { spec, error };
}

/** An operation: its method, its path template, and the path filled in for a unit. */
export interface Operation {
  method: string;
  path: string;
}

/** Operations whose path matches `pattern` (case-insensitive), with the given method. */
export function findOperations(spec: OpenApi, method: string, pattern: RegExp): Operation[] {
  const out: Operation[] = [];
  for (const [path, ops] of Object.entries(spec.paths)) {
    if (pattern.test(path) && ops[method.toLowerCase()]) out.push({ method: method.toUpperCase(), path });
  }
  return out.sort((a, b) => a.path.length - b.path.length);
}

/** Fill `{name}` placeholders of a path template. */
export function fillPath(template: string, values: Record<string, string | number>): string {
  return template.replace(/\{([^}]+)\}/g, (_, name: string) => {
    if (!(name in values)) throw new Error(`no value for {${name}} in ${template}`);
    return encodeURIComponent(String(values[name]));
  });
}

/**
 * The endpoint that starts a job of `kind` for a unit: a dedicated path
 * (…/units/{unit_id}/…calibrat…) or a generic …/units/{unit_id}/jobs taking {kind}.
 */
export function jobStarter(spec: OpenApi, kind: RegExp): { op: Operation; generic: boolean } | null {
  const dedicated = findOperations(spec, "post", /\/api\/units\/\{unit_id\}\//).filter((o) =>
    kind.test(o.path.replace("/api/units/{unit_id}/", "")),
  );
  if (dedicated.length) return { op: dedicated[0], generic: false };
  const generic = findOperations(spec, "post", /\/api\/units\/\{unit_id\}\/jobs$/);
  if (generic.length) return { op: generic[0], generic: true };
  return null;
}

/** The endpoint that cancels a run or a job, if the server has one. */
export function cancelOperation(spec: OpenApi): Operation | null {
  return findOperations(spec, "post", /\/(runs|jobs)\/\{[a-z_]+\}\/cancel$/)[0] ?? null;
}
