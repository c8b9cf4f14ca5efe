/** What the page tells the user: a refused request (the server's own message), the server
 *  being down, and the connection badge in the bar. */
import { ApiError } from "../api";
import { $ } from "../dom";
import type { Store } from "../store";

export class Messages {
  private timer: number | undefined;

  constructor(private readonly store: Store) {
    $("error-close").addEventListener("click", () => this.clear());
    store.on(["serverUp", "wsOpen"], (s) => {
      const down = $("server-down");
      down.hidden = s.serverUp;
      down.textContent = s.serverUp
        ? ""
        : `The Taskstack server at ${location.host} does not answer. The page retries every 2 s; ` +
          "edits are disabled until it is back (start it with `taskstack serve`).";
      document.body.classList.toggle("offline", !s.serverUp);
      const badge = $("connection");
      const [text, cls] = !s.serverUp ? ["server down", "bad"] : !s.wsOpen ? ["telemetry: reconnecting…", "warn"] : ["live", "ok"];
      badge.textContent = text;
      badge.className = `conn ${cls}`;
    });
  }

  error(err: unknown): void {
    const msg = err instanceof Error ? err.message : String(err);
    $("error-text").textContent = msg;
    $("error").hidden = false;
    window.clearTimeout(this.timer);
    this.timer = window.setTimeout(() => this.clear(), 15000);
    if (err instanceof ApiError && err.status === 0) this.store.set({ serverUp: false });
  }

  clear(): void {
    $("error").hidden = true;
  }
}
