/** Joint sliders for the paused robot: one per joint with its name, range and value. Moving one
 *  puts the robot there (PUT /api/sim/joints, accepted only while paused) and a resume runs on
 *  from that pose. Hidden while the simulation runs: the controller owns q then. */
import { call } from "../api";
import { $, h } from "../dom";
import type { Store } from "../store";

type Joints = Awaited<ReturnType<typeof readJoints>>;
const readJoints = () => call("get", "/api/sim/joints");
const UNLIMITED = Math.PI; // [rad] the slider's side where a joint has no limit
const STEP = 0.001; // [rad] slider resolution

export class JointSliders {
  private readonly el = $("joint-sliders");
  private names: string[] = [];
  private inputs: HTMLInputElement[] = [];
  private labels: HTMLElement[] = [];
  /** q as the server has it [rad]; a slider's move changes its own joint only (the others keep
   *  their exact values, not the slider grid's) */
  private q: number[] = [];
  private shown = false;
  private generation = -1;
  private lastStep = -1;
  private sending = false;
  private queued = false;
  private dragging = false;

  constructor(
    store: Store,
    private readonly error: (err: unknown) => void,
  ) {
    store.on(["last"], (s) => {
      const m = s.last;
      if (!m) return;
      if (m.generation !== this.generation) {
        this.generation = m.generation;
        this.names = []; // another robot: rebuilt on the next pause
      }
      if (m.paused && !this.shown) {
        this.shown = true;
        this.lastStep = m.step;
        void this.load();
      } else if (!m.paused && this.shown) {
        this.shown = false;
        this.el.hidden = true;
      } else if (m.paused && m.step !== this.lastStep && !this.dragging && !this.sending) {
        this.lastStep = m.step; // stepped while paused: the sliders follow the robot
        void this.load();
      }
    });
  }

  /** The joints as the server has them, into the sliders (built when the robot changed). */
  private async load(): Promise<void> {
    try {
      const j = await readJoints();
      if (!this.shown) return;
      if (j.joints.join() !== this.names.join()) this.build(j);
      this.show(j.q);
      this.el.hidden = false;
    } catch (err) {
      this.error(err);
    }
  }

  private build(j: Joints): void {
    this.names = [...j.joints];
    this.inputs = [];
    this.labels = [];
    const rows = j.joints.map((name, k) => {
      const lo = j.lower[k] ?? -UNLIMITED;
      const hi = j.upper[k] ?? UNLIMITED;
      const input = h("input", {
        type: "range", min: lo, max: hi, step: STEP, "aria-label": `${name} [rad]`,
        "data-testid": `joint-slider-${name}`, "data-joint": name,
      }) as HTMLInputElement;
      const value = h("span", { class: "joint-value" });
      input.addEventListener("input", () => {
        this.dragging = true;
        this.q[k] = Number(input.value);
        value.textContent = this.q[k].toFixed(3);
        this.send();
      });
      input.addEventListener("change", () => {
        this.dragging = false;
        this.q[k] = Number(input.value);
        this.send();
      });
      this.inputs.push(input);
      this.labels.push(value);
      const range = `[${lo.toFixed(2)}, ${hi.toFixed(2)}] rad`;
      return h("label", { class: "joint-row", title: `${name}: ${range}` },
        h("span", { class: "joint-name" }, name), input, value);
    });
    const head = h("h3", {}, "Joints", h("span", { class: "hint" }, "paused: drag to set q, resume runs on from it"));
    this.el.replaceChildren(head, ...rows);
  }

  private show(q: readonly number[]): void {
    this.q = [...q];
    q.forEach((v, k) => {
      const input = this.inputs[k];
      if (!input) return;
      input.value = String(v);
      this.labels[k].textContent = v.toFixed(3);
    });
  }

  /** Every slider's value to the server, one request at a time (the newest wins). */
  private send(): void {
    if (this.sending) {
      this.queued = true;
      return;
    }
    this.sending = true;
    const q = [...this.q];
    call("put", "/api/sim/joints", { body: { q } })
      .then((j) => {
        if (!this.queued && !this.dragging) this.show(j.q);
      })
      .catch((err) => {
        this.error(err);
        void this.load(); // refused (resumed meanwhile, out of range): show what holds
      })
      .finally(() => {
        this.sending = false;
        if (this.queued) {
          this.queued = false;
          this.send();
        }
      });
  }
}
