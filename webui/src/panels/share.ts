/** Share: a link that opens the same experiment (scene, start state, stack, timeline, solver,
 *  ghost). The share document (GET /api/share) goes in the URL itself — `#x=` and the base64url
 *  of its raw-deflated JSON — when the link stays within URL_LIMIT characters; else the server
 *  keeps it (POST /api/shares) and the link is `#s=<id>`. Opening such a link PUTs the document
 *  (PUT /api/share): the simulation restarts from its start state. */
import { api, ApiError, basePath, type ShareDocument } from "../api";
import { compress, decompress } from "../compress";
import { $, h } from "../dom";

/** Longest link carried whole: what every browser, proxy and chat client passes unharmed. */
export const URL_LIMIT = 2000;

function toBase64Url(bytes: Uint8Array): string {
  let bin = "";
  for (let i = 0; i < bytes.length; i += 0x8000) bin += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(bin).replace(/\+/g, "-").replace(/\//g, "_").replace(/=+$/, "");
}

function fromBase64Url(text: string): Uint8Array {
  const bin = atob(text.replace(/-/g, "+").replace(/_/g, "/"));
  return Uint8Array.from(bin, (c) => c.charCodeAt(0));
}

/** The `#x=` payload of a document: its JSON, raw-deflated, base64url. */
export async function encodeShare(doc: ShareDocument): Promise<string> {
  const raw = new TextEncoder().encode(JSON.stringify(doc));
  return toBase64Url(await compress(raw, "deflate-raw"));
}

export async function decodeShare(payload: string): Promise<unknown> {
  const raw = await decompress(fromBase64Url(payload), "deflate-raw");
  return JSON.parse(new TextDecoder().decode(raw));
}

/** What a location's fragment asks to open: a document in the URL, an id, or nothing. */
export function sharedIn(hash: string): { x: string } | { s: string } | null {
  const p = new URLSearchParams(hash.replace(/^#/, ""));
  const x = p.get("x");
  if (x) return { x };
  const s = p.get("s");
  return s ? { s } : null;
}

/** The site's root above a visitor's session folder (`/lab/s/abc/` → `/lab/`): a link gives
 *  whoever opens it a session of their own. */
export function siteRoot(base: string): string {
  return base.replace(/s\/[^/]+\/$/, "");
}

export class SharePanel {
  private readonly dialog: HTMLDialogElement;
  private readonly link: HTMLInputElement;
  private readonly note: HTMLElement;

  constructor(
    private readonly error: (err: unknown) => void,
    /** after a shared experiment was opened: the page reads the session again */
    private readonly opened: () => Promise<void>,
  ) {
    this.link = h("input", { type: "text", readonly: true, "data-testid": "share-link", "aria-label": "link to this experiment" });
    this.note = h("p", { class: "share-note", "data-testid": "share-note" });
    const copy = h("button", { type: "button", "data-testid": "share-copy" }, "Copy");
    const close = h("button", { type: "button", "data-testid": "share-close" }, "Close");
    this.dialog = h("dialog", { id: "share-dialog", "data-testid": "share-dialog" },
      h("h2", {}, "Share this experiment"), this.link, this.note, h("div", { class: "share-actions" }, copy, close));
    document.body.append(this.dialog);
    copy.addEventListener("click", () => {
      this.link.select();
      void navigator.clipboard?.writeText(this.link.value).catch(() => undefined);
    });
    close.addEventListener("click", () => this.dialog.close());
    $("share").addEventListener("click", () => void this.share().catch(error));
  }

  /** A link to the experiment in force, shown in the dialog; the link. */
  async share(): Promise<string> {
    this.link.value = "";
    const doc = await api.share();
    const base = `${location.origin}${siteRoot(basePath())}${location.search}`;
    const limit = Number($("share").dataset.urlLimit ?? URL_LIMIT); // tests lower it
    let link = `${base}#x=${await encodeShare(doc)}`;
    let how = "The whole experiment is in the link itself.";
    if (link.length > limit) {
      const { id } = await api.postShare(doc);
      link = `${base}#s=${id}`;
      how = "The experiment is too large for a link: this server keeps it under an id (the latest ones are kept).";
    }
    this.link.value = link;
    this.note.textContent = `${how} Opening it restarts the simulation from its start state with this stack, solver and ghost.`;
    this.dialog.showModal();
    this.link.select();
    return link;
  }

  /** Open the experiment the page's URL names (once, at the first connection). */
  async openFromLocation(): Promise<boolean> {
    const what = sharedIn(location.hash);
    if (!what) return false;
    history.replaceState(null, "", `${location.pathname}${location.search}`); // a reload keeps the session
    try {
      const doc = "x" in what ? ((await decodeShare(what.x)) as ShareDocument) : await api.getShare(what.s);
      await api.putShare(doc);
      await this.opened();
    } catch (err) {
      this.error(err instanceof ApiError ? err : new Error(`this link does not open an experiment: ${(err as Error).message}`));
      return false;
    }
    return true;
  }
}
