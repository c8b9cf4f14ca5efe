/** The second row of the top bar: what the preset in force is (its description) and where its
 *  script is — the timeline segment or the assembly cycle — both read from the telemetry
 *  message (its `preset` and `phase`), so they change with the steps the stream reports, not
 *  when a later re-read of the stack lands. */
import type { Phase, PresetList } from "./api";
import { $ } from "./dom";
import { sig } from "./format";
import type { Store } from "./store";

/** The phase as the top bar says it, and its tooltip. Segments are numbered from 1, as the
 *  letter counts them (the stream's `segment` index starts at 0). */
export function phaseText(p: Phase | null | undefined): { text: string; title: string } {
  if (!p) return { text: "", title: "" };
  const span = p.until === null ? `from ${sig(p.since)} s` : `${sig(p.since)}–${sig(p.until)} s`;
  if (p.kind === "segment")
    return {
      text: `segment ${p.index}/${p.count ?? "?"} · ${span} · ${p.name}`,
      title: `timeline segment ${p.index} of ${p.count ?? "?"} in force from t = ${p.since} s: the priority order ${p.name}`,
    };
  return {
    text: `cycle ${p.index} · ${p.name} · ${span}`,
    title: `assembly cycle ${p.index}: ${p.name} from t = ${p.since} s to ${p.until ?? "the end"} s (the progress runs forward, then back)`,
  };
}

/** The description of preset `name` (empty when unknown). */
export function presetDescription(list: PresetList | null, name: string | undefined): string {
  return list?.presets.find((p) => p.name === name)?.description ?? "";
}

export class TopBar {
  private generation = -1;
  private sawTimeline = false;

  constructor(store: Store) {
    const phaseEl = $("phase");
    const descEl = $("preset-description");
    store.on(["last", "presets"], (s) => {
      const m = s.last;
      const name = m?.preset ?? s.presets?.current;
      const desc = presetDescription(s.presets, name);
      if (descEl.textContent !== desc) {
        descEl.textContent = desc;
        descEl.title = desc;
      }
      descEl.dataset.preset = name ?? "";
      if (!m) return;
      if (m.generation !== this.generation) {
        this.generation = m.generation;
        this.sawTimeline = false;
      }
      const phase = m.phase ?? null;
      this.sawTimeline ||= phase?.kind === "segment";
      let { text, title } = phaseText(phase);
      if (this.sawTimeline && phase?.kind !== "segment") {
        text = "timeline off: the stack was edited";
        title = "the stack was edited, so the preset's priority timeline no longer applies (load the preset again to follow it)";
      }
      phaseEl.hidden = text === "";
      if (phaseEl.textContent !== text) phaseEl.textContent = text;
      phaseEl.title = title;
      phaseEl.dataset.kind = phase?.kind ?? "";
      phaseEl.dataset.index = phase ? String(phase.index) : "";
      phaseEl.dataset.t = String(m.t);
    });
  }
}
