/** The simulation in the bar: pause/resume, one step, reset, speed (× real time, or as fast as
 *  it goes), freeze the plots, and the simulated time. */
import { api } from "../api";
import { $ } from "../dom";
import type { Store } from "../store";

export class SimControls {
  constructor(
    private readonly store: Store,
    private readonly error: (err: unknown) => void,
    private readonly onReset: () => void,
    private readonly onFreeze: (frozen: boolean) => void,
  ) {
    $("sim-pause").addEventListener("click", () =>
      this.run(async () => this.setPaused((await api.sim(this.store.state.last?.paused ? "resume" : "pause")).paused)),
    );
    $("sim-step").addEventListener("click", () => this.run(() => api.sim("step")));
    $("sim-reset").addEventListener("click", () =>
      this.run(async () => {
        await api.sim("reset");
        this.onReset();
      }),
    );
    const speed = $<HTMLSelectElement>("sim-speed");
    speed.addEventListener("change", () => this.run(async () => {
      const st = await api.speed(Number(speed.value));
      speed.value = String(st.speed);
    }));
    let frozen = false;
    $("plots-pause").addEventListener("click", () => {
      frozen = !frozen;
      $("plots-pause").textContent = frozen ? "Unfreeze" : "Freeze";
      this.onFreeze(frozen);
    });
    store.on(["last"], (s) => {
      const m = s.last;
      if (!m) return;
      this.setPaused(m.paused);
      const text = `t = ${m.t.toFixed(2)} s · step ${m.step}`;
      const el = $("sim-time");
      if (el.textContent !== text) el.textContent = text;
    });
  }

  private async run(work: () => Promise<unknown>): Promise<void> {
    try {
      await work();
    } catch (err) {
      this.error(err);
    }
  }

  private setPaused(paused: boolean): void {
    const b = $("sim-pause");
    const text = paused ? "Resume" : "Pause";
    if (b.textContent !== text) b.textContent = text;
    b.dataset.paused = String(paused);
  }
}
