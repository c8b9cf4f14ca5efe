/** The 3D robot at the replayed pose: every seek of Replay sends its q (PUT
 *  /api/recording/pose), at most one request in flight and only the newest pose waiting, so a
 *  fast scrub never queues; closing the replay (or the page) gives the live pose back. A server
 *  without a scene (404) is left alone; a pose it refuses (another robot's recording) is said
 *  once per replay. */
import { api, ApiError, apiPath } from "./api";

type Pose = { q: number[]; joints: string[] } | null;
type Send = (pose: Pose) => Promise<unknown>;

const send: Send = (pose) => (pose ? api.replayPose(pose.q, pose.joints) : api.endReplayPose());

export class ReplayPoseSender {
  private inFlight = false;
  private waiting: { pose: Pose } | null = null;
  private active = false;
  private quiet = false; // the server has no scene, or this replay's error was shown

  constructor(
    private readonly error: (err: unknown) => void,
    private readonly put: Send = send,
  ) {
    if (typeof window !== "undefined")
      window.addEventListener("pagehide", () => {
        if (this.active) void fetch(apiPath("/api/recording/pose"), { method: "DELETE", keepalive: true }).catch(() => undefined);
      });
  }

  /** Pose the robot at `q` (one value per name of `joints`); null: the live pose again. */
  set(q: number[] | null, joints: string[] = []): void {
    if (q === null) {
      if (!this.active) return;
      this.active = false;
      this.quiet = false;
      this.enqueue(null);
      return;
    }
    this.active = true;
    if (!this.quiet) this.enqueue({ q, joints });
  }

  /** Resolves once nothing is in flight or waiting (for tests). */
  async idle(): Promise<void> {
    while (this.inFlight) await new Promise((r) => setTimeout(r, 5));
  }

  private enqueue(pose: Pose): void {
    this.waiting = { pose };
    if (!this.inFlight) void this.drain();
  }

  private async drain(): Promise<void> {
    this.inFlight = true;
    try {
      while (this.waiting) {
        const { pose } = this.waiting;
        this.waiting = null;
        try {
          await this.put(pose);
        } catch (err) {
          if (pose === null) continue; // ending: nothing to tell
          if (!(err instanceof ApiError && err.status === 404)) this.error(err);
          this.quiet = true; // said once (or no scene): the rest of this replay stays quiet
          const next = this.waiting as { pose: Pose } | null; // set meanwhile, by set()
          if (next?.pose) this.waiting = null;
        }
      }
    } finally {
      this.inFlight = false;
    }
  }
}
