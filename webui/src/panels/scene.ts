/** The Viser 3D scene (its URL from GET /api/health) in an iframe, with a reset-camera button
 *  over its corner; `?scene=0` hides it (slow machines without a GPU; the interaction tests use
 *  it). The server frames every tab's camera on the robot; `resetCamera()` asks it again. */
import { api } from "../api";
import { $, h } from "../dom";
import type { Store } from "../store";

/** Frame the 3D view on the robot again (the button, and the C key); nothing while no scene
 *  is shown. */
export async function resetCamera(): Promise<void> {
  if (!document.querySelector("#scene iframe")) return;
  await api.resetCamera();
}

export class ScenePanel {
  private url: string | null | undefined = undefined;
  readonly off = new URLSearchParams(location.search).get("scene") === "0";

  constructor(
    store: Store,
    private readonly error: (err: unknown) => void = () => undefined,
  ) {
    store.on(["viserUrl"], (s) => s.viserUrl !== undefined && this.show(s.viserUrl));
  }

  private show(url: string | null): void {
    if (this.off) url = null;
    if (this.url === url) return;
    this.url = url;
    const el = $("scene");
    if (!url) {
      el.replaceChildren(h("div", { class: "scene-off" }, this.off ? "3D scene hidden (?scene=0)" : "3D scene off (the server runs without Viser)"));
      return;
    }
    const u = new URL(url, location.href);
    if (["0.0.0.0", "127.0.0.1", "localhost"].includes(u.hostname) && location.hostname !== "")
      u.hostname = location.hostname; // the page's host, so that a remote browser reaches the scene
    const reset = h("button", { type: "button", class: "scene-reset", "data-testid": "reset-camera", title: "frame the robot again (C)" }, "Reset view");
    reset.addEventListener("click", () => void resetCamera().catch(this.error));
    el.replaceChildren(h("iframe", { src: u.toString(), title: "3D scene (Viser)" }), reset);
  }
}
