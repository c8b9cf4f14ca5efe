import { afterEach, describe, expect, it, vi } from "vitest";
import { api, ApiError } from "../src/api";

afterEach(() => vi.unstubAllGlobals());

function reply(status: number, body: unknown) {
  return vi.fn(async (_path: string, _init?: RequestInit) => new Response(typeof body === "string" ? body : JSON.stringify(body), { status }));
}

describe("api", () => {
  it("sends the edit bodies of the server contract", async () => {
    const f = reply(200, { version: 2, document: { levels: [] }, disabled: [] });
    vi.stubGlobal("fetch", f);
    await api.moveTask("t", 3, null);
    await api.moveTask("t", 1, 0);
    await api.moveLevel(2, 1);
    await api.patchLevel(1, 10);
    await api.patchTask("a b", false);
    const calls = f.mock.calls.map(([path, init]) => [init?.method, path, init?.body]);
    expect(calls).toEqual([
      ["POST", "/api/stack/move", '{"task":"t","level":3}'],
      ["POST", "/api/stack/move", '{"task":"t","level":1,"index":0}'],
      ["POST", "/api/stack/levels/move", '{"from":2,"to":1}'],
      ["PATCH", "/api/stack/levels/1", '{"gamma":10}'],
      ["PATCH", "/api/stack/tasks/a%20b", '{"enabled":false}'],
    ]);
  });

  it("turns a rejection into an ApiError with the server's message and fields", async () => {
    vi.stubGlobal("fetch", reply(422, { message: "solver.ts: 0.0033 s is not a multiple of 0.001 s", detail: [{ field: "solver.ts", msg: "x" }] }));
    const err = await api.putSolver({ Ts: 0.0033 }).catch((e) => e);
    expect(err).toBeInstanceOf(ApiError);
    expect(err.status).toBe(422);
    expect(err.fields).toEqual(["solver.ts"]);
    expect(err.message).toMatch(/PUT \/api\/solver rejected \(422\): solver\.ts: 0\.0033 s/);
  });

  it("says when the server does not answer, and survives a non-JSON error body", async () => {
    vi.stubGlobal("fetch", vi.fn(async () => { throw new TypeError("Failed to fetch"); }));
    const down = await api.stack().catch((e) => e);
    expect(down.status).toBe(0);
    expect(down.message).toMatch(/does not answer/);
    vi.stubGlobal("fetch", reply(502, "Bad Gateway"));
    const bad = await api.health().catch((e) => e);
    expect(bad.message).toMatch(/502.*Bad Gateway/);
  });
});
