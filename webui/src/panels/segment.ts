/** Which segment of the preset's priority timeline is in force (the didactical preset switches
 *  priorities at given times until the stack is edited), by the stream's 0-based `segment`
 *  index: kept as data (data-segment, data-timeline and its text) for scripts and tests, not
 *  shown — the top bar shows the segment, numbered from 1 as the letter does (topbar.ts). */
import { $ } from "../dom";
import type { Store } from "../store";

export class SegmentBadge {
  private segment = -1;
  private since: number | null = null;
  private generation = -1;
  private hadTimeline = false;

  constructor(store: Store) {
    const el = $("segment");
    store.on(["last", "view"], (s) => {
      const m = s.last;
      if (!m || !s.view) return;
      if (m.generation !== this.generation) {
        this.generation = m.generation;
        this.hadTimeline = false;
        this.segment = -1;
      }
      const timeline = s.view.timeline;
      this.hadTimeline ||= timeline;
      const seg = m.segment ?? 0;
      if (seg !== this.segment || (this.since !== null && m.t < this.since)) {
        this.segment = seg;
        this.since = m.t;
      }
      let text = "";
      let cls = "segment";
      if (timeline) {
        // the order only once the stack shown is the one the stream reports (re-read on a switch)
        const order = s.view.version === m.version ? `: ${s.view.document.levels.slice(1).map((l) => l.name).join(" ≻ ")}` : "";
        text = `timeline · segment ${seg}${seg > 0 && this.since !== null ? ` since t ≈ ${this.since.toFixed(1)} s` : ""}${order}`;
      } else if (this.hadTimeline) {
        text = "timeline off: the stack was edited (switch the preset again to follow it)";
        cls += " off";
      }
      el.hidden = true; // the top bar says it (one place, one numbering)
      if (el.textContent !== text) el.textContent = text;
      el.className = cls;
      el.dataset.segment = String(seg);
      el.dataset.timeline = String(timeline);
    });
  }
}
