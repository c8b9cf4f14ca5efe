/** Record: the server keeps every step of the live run (POST /api/recording/start … stop) and
 *  the page downloads it as one gzip-compressed file (GET /api/recording) that Replay and
 *  `taskstack replay FILE` read. While it records, the button shows the recorded time. */
import { api, type RecordingStatus } from "../api";
import { compress } from "../compress";
import { $, h } from "../dom";
import { figuresText, type MetricsJson } from "../recording-file";

const POLL_MS = 500;

export class RecordPanel {
  private readonly button: HTMLButtonElement;
  private readonly figures: HTMLElement;
  private readonly download: HTMLAnchorElement;
  private readonly result: HTMLElement;
  private timer = 0;
  private recording = false;

  constructor(private readonly error: (err: unknown) => void) {
    this.button = $<HTMLButtonElement>("record");
    this.figures = h("span", { class: "record-figures", "data-testid": "record-figures", title: "the recorded run's figures (taskstack replay computes the same)" });
    this.download = h("a", { class: "record-download", "data-testid": "record-download" }, "Download");
    const close = h("button", { type: "button", "aria-label": "dismiss" }, "×");
    this.result = h("div", { class: "record-result", "data-testid": "record-result", hidden: true },
      h("b", {}, "Recorded:"), this.figures, this.download, close);
    close.addEventListener("click", () => (this.result.hidden = true));
    (document.getElementById("topbar") ?? document.querySelector("header.bar"))?.after(this.result);
    this.button.addEventListener("click", () => void this.toggle().catch((err) => this.fail(err)));
    void api.recording("status").then((s) => s.recording && this.show(s)).catch(() => undefined); // one already running
  }

  private fail(err: unknown): void {
    this.error(err);
    void api.recording("status").then((s) => this.show(s)).catch(() => undefined);
  }

  private async toggle(): Promise<void> {
    this.button.disabled = true;
    try {
      if (this.recording) await this.stop(await api.recording("stop"));
      else this.show(await api.recording("start"));
    } finally {
      this.button.disabled = false;
    }
  }

  private show(s: RecordingStatus): void {
    this.recording = s.recording;
    const span = s.t_start !== null && s.t_end !== null ? s.t_end - s.t_start : 0;
    this.button.textContent = s.recording ? `■ Stop (${span.toFixed(1)} s)` : "● Record";
    this.button.classList.toggle("recording", s.recording);
    this.button.dataset.state = s.recording ? "recording" : (s.ended ?? "idle");
    window.clearTimeout(this.timer);
    if (s.recording) {
      this.result.hidden = true;
      this.timer = window.setTimeout(() => void this.poll(), POLL_MS);
    }
  }

  private async poll(): Promise<void> {
    const s = await api.recording("status").catch(() => null);
    if (!s) return;
    if (!s.recording && s.ended) await this.stop(s); // ended by a reset or when full
    else this.show(s);
  }

  /** An ended recording: its figures, and its file behind the download link. */
  private async stop(s: RecordingStatus): Promise<void> {
    this.show(s);
    if (s.metrics) this.figures.textContent = figuresText(s.metrics as unknown as MetricsJson);
    this.figures.title = s.ended === "stopped" ? "the recorded run's figures" : `the recording ended: ${s.ended}`;
    const file = await api.recordingFile();
    const gz = await compress(new TextEncoder().encode(JSON.stringify(file)), "gzip");
    if (this.download.href) URL.revokeObjectURL(this.download.href);
    this.download.href = URL.createObjectURL(new Blob([gz as BlobPart], { type: "application/gzip" }));
    const stamp = new Date().toISOString().slice(0, 19).replace(/[:T]/g, "-");
    this.download.download = `taskstack-${String(file.preset ?? "run")}-${stamp}.json.gz`;
    this.result.hidden = false;
  }
}
