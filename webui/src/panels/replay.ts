/** Replay: a recording file (Record's download, .json or .json.gz) played in the page. A bar
 *  under the top bar holds play/pause, a time scrubber and the recording's figures; the live
 *  plots show the recording up to the scrubbed time (the live stream is held off them while a
 *  replay is open), fed at the stream's own rate so that they look as they did live; `onPose`
 *  gets the recorded q at every seek (null when the replay closes: the live pose again). */
import { $, h } from "../dom";
import { figuresOf, figuresText, readRecording, type RecordJson, type RecordingFile } from "../recording-file";
import type { TelemetryBuffer } from "../telemetry";
import type { TelemetryMessage } from "../telemetry-message";

const STREAM_RATE = 30; // [Hz] what the live plots receive (the WebSocket's rate)
const REPLAY_GENERATION = -7; // a generation no live message has: the buffer starts afresh
const PLAY_MS = 100; // [ms] between frames while playing

export class ReplayPanel {
  /** a replay is open: the live stream does not feed the plots */
  active = false;
  private rec: RecordingFile | null = null;
  private stride = 1;
  private playing = 0;
  private readonly bar: HTMLElement;
  private readonly scrubber: HTMLInputElement;
  private readonly time: HTMLElement;
  private readonly figures: HTMLElement;
  private readonly title: HTMLElement;
  private readonly play: HTMLButtonElement;
  private readonly file: HTMLInputElement;

  constructor(
    private readonly buf: TelemetryBuffer,
    private readonly error: (err: unknown) => void,
    /** the recorded q at the scrubbed step (for whatever poses a robot); null: back to live */
    private readonly onPose: (q: number[] | null, joints: string[]) => void = () => undefined,
  ) {
    this.file = h("input", { type: "file", accept: ".json,.gz,application/json,application/gzip", hidden: true, "data-testid": "replay-file" });
    this.scrubber = h("input", { type: "range", min: 0, max: 0, step: 1, value: 0, "data-testid": "replay-scrubber", "aria-label": "replay time" });
    this.time = h("span", { class: "replay-time", "data-testid": "replay-time" });
    this.figures = h("span", { class: "replay-figures", "data-testid": "replay-figures" });
    this.title = h("b", { class: "replay-title" });
    this.play = h("button", { type: "button", "data-testid": "replay-play" }, "▶ Play");
    const close = h("button", { type: "button", "data-testid": "replay-close", title: "back to the live run" }, "Back to live");
    this.bar = h("div", { class: "replay-bar", "data-testid": "replay-bar", hidden: true },
      this.title, this.play, this.scrubber, this.time, this.figures, close);
    (document.getElementById("topbar") ?? document.querySelector("header.bar"))?.after(this.bar);
    document.body.append(this.file);
    $("replay").addEventListener("click", () => this.file.click());
    this.file.addEventListener("change", () => void this.load().catch(error));
    this.scrubber.addEventListener("input", () => this.seek(Number(this.scrubber.value)));
    this.play.addEventListener("click", () => (this.playing ? this.pause() : this.start()));
    close.addEventListener("click", () => this.close());
  }

  private async load(): Promise<void> {
    const f = this.file.files?.[0];
    this.file.value = "";
    if (!f) return;
    await this.open(await readRecording(new Uint8Array(await f.arrayBuffer())), f.name);
  }

  /** Show ``rec`` at its first step (its figures computed from its records). */
  async open(rec: RecordingFile, name = rec.preset): Promise<void> {
    if (!rec.records.length) throw new Error("this recording holds no step");
    this.pause();
    this.rec = rec;
    this.active = true;
    this.stride = Math.max(1, Math.round(1 / (STREAM_RATE * rec.ts)));
    this.title.textContent = `Replay: ${name}`;
    this.title.title = `${rec.preset}, ${rec.method}+${rec.regularization}, ts = ${rec.ts} s`;
    this.figures.textContent = figuresText(figuresOf(rec));
    this.scrubber.max = String(rec.records.length - 1);
    this.bar.hidden = false;
    document.body.classList.add("replaying");
    this.seek(rec.records.length - 1);
  }

  /** The plots and the pose at record ``k`` (the plots' window up to it). */
  seek(k: number): void {
    const rec = this.rec;
    if (!rec) return;
    const recs = rec.records;
    const i = Math.max(0, Math.min(recs.length - 1, Math.round(k)));
    this.scrubber.value = String(i);
    const t = recs[i].t;
    this.time.textContent = `t = ${t.toFixed(2)} s (${(t - recs[0].t).toFixed(2)} s of ${(recs[recs.length - 1].t - recs[0].t).toFixed(2)} s)`;
    this.buf.clear();
    this.buf.generation = REPLAY_GENERATION;
    let j = i;
    while (j > 0 && recs[j - 1].t >= t - this.buf.window) j--;
    j -= j % this.stride; // the same samples at every seek: the plots do not flicker
    for (; j <= i; j += this.stride) this.buf.push(this.message(recs[j], rec));
    if (j - this.stride !== i) this.buf.push(this.message(recs[i], rec)); // the scrubbed step itself
    this.onPose(recs[i].q, rec.joints);
  }

  private message(r: RecordJson, rec: RecordingFile): TelemetryMessage {
    return {
      type: "telemetry", generation: REPLAY_GENERATION, step: r.step, t: r.t, levels: r.levels,
      violations: r.violations, joints_actuated: r.joints_actuated, solver_time_s: r.solver_time_s,
      qdot_cmd: r.qdot_cmd, joints: rec.joints, ok: r.ok, status: r.status,
      progress: r.progress, progress_rate: r.progress_rate, q: r.q,
    } as unknown as TelemetryMessage;
  }

  private start(): void {
    const rec = this.rec;
    if (!rec) return;
    if (Number(this.scrubber.value) >= rec.records.length - 1) this.seek(0);
    const perFrame = Math.max(1, Math.round(PLAY_MS / 1000 / rec.ts)); // real time
    this.play.textContent = "❚❚ Pause";
    this.playing = window.setInterval(() => {
      const next = Number(this.scrubber.value) + perFrame;
      this.seek(next);
      if (next >= rec.records.length - 1) this.pause();
    }, PLAY_MS);
  }

  private pause(): void {
    window.clearInterval(this.playing);
    this.playing = 0;
    this.play.textContent = "▶ Play";
  }

  /** Back to the live run: the stream feeds the plots again. */
  close(): void {
    this.pause();
    this.rec = null;
    this.active = false;
    this.bar.hidden = true;
    document.body.classList.remove("replaying");
    this.buf.generation = -1;
    this.buf.clear();
    this.onPose(null, []);
  }
}
