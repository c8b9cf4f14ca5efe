import { afterEach, describe, expect, it, vi } from "vitest";
import { api, apiPath, basePath } from "../src/api";

afterEach(() => vi.unstubAllGlobals());

describe("basePath", () => {
  it("is the folder of the page's path: the root, a visitor's session, a proxy's prefix", () => {
    expect(basePath("/")).toBe("/");
    expect(basePath("/index.html")).toBe("/");
    expect(basePath("/s/abc_-1/")).toBe("/s/abc_-1/");
    expect(basePath("/lab/taskstack/s/x/index.html")).toBe("/lab/taskstack/s/x/");
    expect(basePath("")).toBe("/");
  });

  it("puts API paths under the base, with one slash", () => {
    expect(apiPath("/api/stack", "/")).toBe("/api/stack");
    expect(apiPath("/ws/telemetry", "/s/abc/")).toBe("/s/abc/ws/telemetry");
  });

  it("addresses the requests of a page under /s/{id}/ to its session", async () => {
    vi.stubGlobal("location", { pathname: "/s/abc/" });
    const f = vi.fn(async (_path: string, _init?: RequestInit) => new Response("{}", { status: 200 }));
    vi.stubGlobal("fetch", f);
    await api.patchTask("a b", { enabled: false });
    expect(f.mock.calls[0][0]).toBe("/s/abc/api/stack/tasks/a%20b");
  });
});
