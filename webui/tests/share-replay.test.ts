import { describe, expect, it } from "vitest";
import type { ShareDocument } from "../src/api";
import { compress } from "../src/compress";
import { decodeShare, encodeShare, sharedIn, siteRoot } from "../src/panels/share";
import { figuresOf, figuresText, readRecording, RecordingError, type RecordingFile, type RecordJson } from "../src/recording-file";

const doc = {
  format: "taskstack-share",
  version: 1,
  experiment: { name: "interactive", model: "iiwa", stack: { levels: [{ name: "limits", tasks: [] }] } },
  ghost: { method: "slp", regularization: "l1", qp_backend: "daqp", gamma: null },
} as unknown as ShareDocument;

function record(step: number, ok: boolean, violations: (number | null)[]): RecordJson {
  return {
    step, t: step * 0.005, q: [0.1, 0.2], qdot_cmd: [0, 0], levels: ["a", "regularization"], violations,
    joints_actuated: 1, ok, status: ok ? "optimal" : "infeasible_hard", solver_time_s: 1e-5,
    progress: { s: 0.5 }, progress_rate: { s: 0.2 },
  };
}

const recording: RecordingFile = {
  format: "taskstack-recording", version: 1, preset: "x", ts: 0.005, joints: ["j1", "j2"], method: "wlp",
  regularization: "l1", experiment: {}, stacks: [],
  records: [record(0, true, [0.25, 1]), record(1, false, [null, null]), record(2, true, [0.5, 2])],
};

describe("share links", () => {
  it("carry the document whole in #x=, in URL-safe characters", async () => {
    const payload = await encodeShare(doc);
    expect(payload).toMatch(/^[A-Za-z0-9_-]+$/);
    expect(await decodeShare(payload)).toEqual(doc);
    expect(sharedIn(`#x=${payload}`)).toEqual({ x: payload });
  });

  it("name a stored id with #s=, and nothing else is a share", () => {
    expect(sharedIn("#s=0123456789abcdef")).toEqual({ s: "0123456789abcdef" });
    expect(sharedIn("")).toBeNull();
    expect(sharedIn("#other=1")).toBeNull();
  });

  it("point at the site's root, never at the sharer's own session", () => {
    expect(siteRoot("/")).toBe("/");
    expect(siteRoot("/s/abc_-1/")).toBe("/");
    expect(siteRoot("/lab/taskstack/s/x/")).toBe("/lab/taskstack/");
  });
});

describe("recording files", () => {
  it("give the figures compute_metrics gives: failed steps left out of the violations", () => {
    const f = figuresOf(recording);
    expect(f.steps).toBe(3);
    expect(f.duration_s).toBeCloseTo(0.015, 15);
    expect(f.failures).toBe(1);
    expect(f.progress_final.s).toBe(0.5 + 0.005 * 0.2);
    expect(f.levels).toEqual([{ name: "a", violation_max: 0.5 }, { name: "regularization", violation_max: 2 }]);
    expect(figuresText(f)).toBe("3 steps · 0.015 s · 1 failed · progress: s 0.5010 · max violation: a 0.500, regularization 2.00");
  });

  it("are read from JSON or gzip, and a wrong file is named", async () => {
    const raw = new TextEncoder().encode(JSON.stringify(recording));
    expect((await readRecording(raw)).records.length).toBe(3);
    expect((await readRecording(await compress(raw, "gzip"))).records.length).toBe(3);
    await expect(readRecording(new TextEncoder().encode('{"format": "x"}'))).rejects.toThrow(/format/);
    const bad = { ...recording, records: [{ t: 0 }] };
    await expect(readRecording(new TextEncoder().encode(JSON.stringify(bad)))).rejects.toThrow(RecordingError);
  });
});
