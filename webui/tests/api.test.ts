import { afterEach, describe, expect, it, vi } from "vitest";
import { api, ApiError } from "../src/api";

afterEach(() => vi.unstubAllGlobals());

function reply(status: number, body: unknown) {
  return vi.fn(async (_path: string, _init?: RequestInit) => new Response(typeof body === "string" ? body : JSON.stringify(body), { status }));
}

const calls = (f: ReturnType<typeof reply>) => f.mock.calls.map(([path, init]) => [init?.method, path, init?.body]);

describe("api", () => {
  it("sends the edit bodies of the server contract, path parameters encoded", async () => {
    const f = reply(200, { version: 2, document: { levels: [] }, disabled: [], timeline: false });
    vi.stubGlobal("fetch", f);
    await api.moveTask("t", 3, null);
    await api.moveTask("t", 1, 0);
    await api.moveLevel(2, 1);
    await api.patchLevel(1, { gamma: 10 });
    await api.patchLevel(2, { name: "reach" });
    await api.patchTask("a b", { enabled: false });
    await api.patchTask("x", { parameters: { gain: 2 } });
    await api.addLevel();
    await api.removeLevel(3);
    await api.addTask(2, { name: "n", type: "regularization" });
    await api.removeTask("n");
    await api.putTarget("left_reach", [0.1, 0.2, 0.3]);
    expect(calls(f)).toEqual([
      ["POST", "/api/stack/move", '{"task":"t","level":3}'],
      ["POST", "/api/stack/move", '{"task":"t","level":1,"index":0}'],
      ["POST", "/api/stack/levels/move", '{"from":2,"to":1}'],
      ["PATCH", "/api/stack/levels/1", '{"gamma":10}'],
      ["PATCH", "/api/stack/levels/2", '{"name":"reach"}'],
      ["PATCH", "/api/stack/tasks/a%20b", '{"enabled":false}'],
      ["PATCH", "/api/stack/tasks/x", '{"parameters":{"gain":2}}'],
      ["POST", "/api/stack/levels", "{}"],
      ["DELETE", "/api/stack/levels/3", undefined],
      ["POST", "/api/stack/tasks", '{"level":2,"task":{"name":"n","type":"regularization"}}'],
      ["DELETE", "/api/stack/tasks/n", undefined],
      ["PUT", "/api/targets/left_reach", '{"target":[0.1,0.2,0.3]}'],
    ]);
  });

  it("sends the solver, ghost, speed and LP requests", async () => {
    const f = reply(200, {});
    vi.stubGlobal("fetch", f);
    await api.putSolver({ ts: 0.01, rate_bound: null });
    await api.putGhost({ method: "slp", regularization: "l1", qp_backend: "daqp", gamma: null });
    await api.ghostOff();
    await api.syncGhost();
    await api.speed(0);
    await api.lp("ghost");
    await api.sim("step");
    expect(calls(f)).toEqual([
      ["PUT", "/api/solver", '{"ts":0.01,"rate_bound":null}'],
      ["PUT", "/api/ghost", '{"method":"slp","regularization":"l1","qp_backend":"daqp","gamma":null}'],
      ["DELETE", "/api/ghost", undefined],
      ["POST", "/api/ghost/sync", undefined],
      ["PUT", "/api/sim/speed", '{"factor":0}'],
      ["GET", "/api/lp?robot=ghost", undefined],
      ["POST", "/api/sim/step", undefined],
    ]);
  });

  it("turns a rejection into an ApiError with the server's message, fields and conflict", async () => {
    const conflict = [{ task: "velocity_limits", row: 8 }, { task: "acceleration_limits", row: 8 }];
    vi.stubGlobal("fetch", reply(422, {
      message: "stack.levels.0: the hard level is infeasible now: velocity_limits[8], acceleration_limits[8]",
      detail: [{ field: "stack.levels.0", msg: "x", loc: [], type: "invalid" }],
      conflict,
    }));
    const err = await api.patchTask("velocity_limits", { parameters: { limit: 0 } }).catch((e) => e);
    expect(err).toBeInstanceOf(ApiError);
    expect(err.status).toBe(422);
    expect(err.fields).toEqual(["stack.levels.0"]);
    expect(err.conflict).toEqual(conflict);
    expect(err.reason).toMatch(/^stack\.levels\.0: the hard level is infeasible/);
    expect(err.message).toMatch(/PATCH \/api\/stack\/tasks\/velocity_limits rejected \(422\): stack\.levels\.0/);
  });

  it("says when the server does not answer, and survives a non-JSON error body", async () => {
    vi.stubGlobal("fetch", vi.fn(async () => { throw new TypeError("Failed to fetch"); }));
    const down = await api.stack().catch((e) => e);
    expect(down.status).toBe(0);
    expect(down.message).toMatch(/does not answer/);
    vi.stubGlobal("fetch", reply(502, "Bad Gateway"));
    const bad = await api.health().catch((e) => e);
    expect(bad.message).toMatch(/502.*Bad Gateway/);
    expect(bad.conflict).toEqual([]);
  });
});
