/** The typed API client: openapi-fetch over the types generated from the backend's OpenAPI. */
import createClient, { type Middleware } from "openapi-fetch";
import type { components, paths } from "./schema";

export type Schemas = components["schemas"];
export type User = Schemas["UserOut"];
export type Unit = Schemas["UnitOut"];
export type UnitStatus = Schemas["UnitStatusOut"];
export type ParameterSet = Schemas["ParameterSetOut"];
export type ParameterSetSummary = Schemas["ParameterSetSummary"];
export type Diff = Schemas["DiffOut"];
export type AuditEvent = Schemas["AuditEventOut"];
export type Run = Schemas["RunOut"];
export type Role = User["role"];

const TOKEN_KEY = "throttlelab.token";

let token: string | null = sessionStorage.getItem(TOKEN_KEY);
let onUnauthorized: () => void = () => {};

export function setToken(value: string | null): void {
  token = value;
  if (value) sessionStorage.setItem(TOKEN_KEY, value);
  else sessionStorage.removeItem(TOKEN_KEY);
}

export function getToken(): string | null {
  return token;
}

export function setUnauthorizedHandler(handler: () => void): void {
  onUnauthorized = handler;
}

const auth: Middleware = {
  onRequest({ request }) {
    if (token) request.headers.set("Authorization", `Bearer ${token}`);
    return request;
  },
  onResponse({ response, request }) {
    if (response.status === 401 && !request.url.endsWith("/api/auth/login")) onUnauthorized();
    return response;
  },
};

export const api = createClient<paths>({ baseUrl: window.location.origin });
api.use(auth);

/** A readable message from an API error body ({detail, field} or FastAPI's 422 list). */
export function errorText(error: unknown, response?: Response): string {
  const status = response ? `${response.status} ` : "";
  if (error && typeof error === "object" && "detail" in error) {
    const detail = (error as { detail: unknown; field?: string | null }).detail;
    const field = (error as { field?: string | null }).field;
    if (typeof detail === "string") return `${status}${field ? `${field}: ` : ""}${detail}`.trim();
    if (Array.isArray(detail)) {
      return (
        status +
        detail
          .map((d: { loc?: unknown[]; msg?: string }) =>
            `${(d.loc ?? []).filter((p) => p !== "body").join(".")}: ${d.msg ?? "invalid"}`,
          )
          .join("; ")
      ).trim();
    }
  }
  if (error instanceof Error) return error.message;
  return `${status}request failed`.trim();
}

/** Unwrap an openapi-fetch result: the data, or throw an Error with a readable message. */
export async function must<T>(
  p: Promise<{ data?: T; error?: unknown; response: Response }>,
): Promise<T> {
  let r: { data?: T; error?: unknown; response: Response };
  try {
    r = await p;
  } catch (e) {
    throw new Error(`cannot reach the server (${(e as Error).message})`);
  }
  if (r.error !== undefined || !r.response.ok) throw new Error(errorText(r.error, r.response));
  return r.data as T;
}

/**
 * An untyped JSON request for endpoints discovered in the OpenAPI at run time (jobs that
 * may not exist on every server); throws with the API's message on error.
 */
export async function rawJson<T>(method: string, path: string, body?: unknown): Promise<T> {
  const headers: Record<string, string> = { Accept: "application/json" };
  if (token) headers.Authorization = `Bearer ${token}`;
  if (body !== undefined) headers["Content-Type"] = "application/json";
  let response: Response;
  try {
    response = await fetch(path, { method, headers, body: body === undefined ? undefined : JSON.stringify(body) });
  } catch (e) {
    throw new Error(`cannot reach the server (${(e as Error).message})`);
  }
  const text = await response.text();
  const data = text ? JSON.parse(text) : undefined;
  if (!response.ok) throw new Error(errorText(data, response));
  return data as T;
}

/** Download an export with the bearer token and hand it to the browser as a file. */
export async function download(path: string, fallbackName: string): Promise<string> {
  const response = await fetch(path, { headers: token ? { Authorization: `Bearer ${token}` } : {} });
  if (!response.ok) {
    let body: unknown;
    try {
      body = await response.json();
    } catch {
      body = undefined;
    }
    throw new Error(errorText(body, response));
  }
  const disposition = response.headers.get("Content-Disposition") ?? "";
  const name = /filename="([^"]+)"/.exec(disposition)?.[1] ?? fallbackName;
  const url = URL.createObjectURL(await response.blob());
  const a = document.createElement("a");
  a.href = url;
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
  return name;
}
