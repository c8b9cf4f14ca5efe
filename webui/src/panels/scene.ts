/** The Viser 3D scene (its URL from GET /api/health) in an iframe; `?scene=0` hides it (slow
 *  machines without a GPU; the interaction tests use it). */
import { $, h } from "../dom";
import type { Store } from "../store";

export class ScenePanel {
  private url: string | null | undefined = undefined;
  readonly off = new URLSearchParams(location.search).get("scene") === "0";

  constructor(store: Store) {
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
    el.replaceChildren(h("iframe", { src: u.toString(), title: "3D scene (Viser)" }));
  }
}
