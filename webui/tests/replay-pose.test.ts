import { describe, expect, it } from "vitest";
import { ApiError } from "../src/api";
import { ReplayPoseSender } from "../src/replay-pose";

type Pose = { q: number[]; joints: string[] } | null;

/** A server whose replies the test releases one by one. */
function fakeServer(fail?: (pose: Pose) => ApiError | null) {
  const sent: Pose[] = [];
  const pending: (() => void)[] = [];
  const put = (pose: Pose) =>
    new Promise<void>((resolve, reject) => {
      sent.push(pose);
      pending.push(() => {
        const err = fail?.(pose);
        if (err) reject(err);
        else resolve();
      });
    });
  const release = async () => {
    while (pending.length) {
      pending.shift()!();
      await new Promise((r) => setTimeout(r, 0));
    }
  };
  return { sent, put, release };
}

const J = ["a", "b"];

describe("ReplayPoseSender", () => {
  it("sends the first pose and then only the newest of a fast scrub", async () => {
    const srv = fakeServer();
    const s = new ReplayPoseSender(() => undefined, srv.put);
    for (let i = 0; i < 5; i++) s.set([i, i], J);
    await srv.release();
    await s.idle();
    expect(srv.sent).toEqual([{ q: [0, 0], joints: J }, { q: [4, 4], joints: J }]);
  });

  it("closing the replay gives the live pose back, once", async () => {
    const srv = fakeServer();
    const s = new ReplayPoseSender(() => undefined, srv.put);
    s.set(null); // no replay open: nothing to end
    s.set([1, 2], J);
    await srv.release();
    s.set(null);
    s.set(null);
    await srv.release();
    await s.idle();
    expect(srv.sent).toEqual([{ q: [1, 2], joints: J }, null]);
  });

  it("a refused pose is reported once per replay; a server without a scene not at all", async () => {
    const refused = new ApiError(422, "unknown joint 'a'");
    const srv = fakeServer((p) => (p ? refused : null));
    const errors: unknown[] = [];
    const s = new ReplayPoseSender((e) => errors.push(e), srv.put);
    s.set([1, 2], J);
    await srv.release();
    s.set([3, 4], J); // quiet now: not sent
    s.set(null);
    await srv.release();
    s.set([5, 6], J); // a new replay tries again
    await srv.release();
    await s.idle();
    expect(errors).toEqual([refused, refused]);
    expect(srv.sent).toEqual([{ q: [1, 2], joints: J }, null, { q: [5, 6], joints: J }]);

    const none = fakeServer((p) => (p ? new ApiError(404, "--no-scene") : null));
    const quiet: unknown[] = [];
    const t = new ReplayPoseSender((e) => quiet.push(e), none.put);
    t.set([1, 2], J);
    await none.release();
    t.set([3, 4], J);
    await none.release();
    await t.idle();
    expect(quiet).toEqual([]);
    expect(none.sent).toEqual([{ q: [1, 2], joints: J }]);
  });
});
