/** The stack's tools: add a level, undo and redo this page's edits, export and import the stack. */
import { api } from "../api";
import { $, h } from "../dom";
import type { Editor } from "../edits";
import { exportStack, importStack, type Format } from "../stack-file";
import type { Store } from "../store";

export class StackToolbar {
  private format: Format = "json";

  constructor(
    private readonly store: Store,
    private readonly editor: Editor,
  ) {
    $("add-level").addEventListener("click", () => void editor.stack("add level", () => api.addLevel(), { busy: "level:new" }));
    const undo = $<HTMLButtonElement>("undo");
    undo.addEventListener("click", () => void editor.undo());
    const showUndo = () => {
      const top = editor.history.peek();
      undo.disabled = !top;
      undo.title = top ? `undo: ${top.label} (puts the stack in force before it back, whole; Ctrl+Z)` : "nothing to undo";
      undo.dataset.depth = String(editor.history.size);
    };
    editor.history.onChange(showUndo);
    showUndo();
    const redo = $<HTMLButtonElement>("redo");
    redo.addEventListener("click", () => void editor.redo());
    const showRedo = () => {
      const top = editor.history.peekRedo();
      redo.disabled = !top;
      redo.title = top ? `redo: ${top.label} (Ctrl+Shift+Z)` : "nothing to redo";
      redo.dataset.depth = String(editor.history.redoSize);
    };
    editor.history.onChange(showRedo);
    showRedo();
    $("export-stack").addEventListener("click", () => this.openExport());
    $("import-stack").addEventListener("click", () => this.openImport());
    this.wireExport();
    this.wireImport();
  }

  // ---------------------------------------------------------------- export
  private exportText(): string {
    const d = this.store.state.view?.document;
    return d ? exportStack(d, this.format) : "";
  }

  private openExport(): void {
    const dlg = $<HTMLDialogElement>("export-dialog");
    $<HTMLTextAreaElement>("export-text").value = this.exportText();
    dlg.showModal();
  }

  private wireExport(): void {
    for (const f of ["json", "yaml"] as const) {
      $(`export-${f}`).addEventListener("change", () => {
        this.format = f;
        $<HTMLTextAreaElement>("export-text").value = this.exportText();
      });
    }
    $("export-download").addEventListener("click", () => {
      const d = this.store.state.view?.document;
      if (!d) return;
      const blob = new Blob([this.exportText()], { type: this.format === "json" ? "application/json" : "application/yaml" });
      const a = h("a", { href: URL.createObjectURL(blob), download: `${d.name || "stack"}.${this.format === "json" ? "json" : "yaml"}` });
      document.body.append(a);
      a.click();
      a.remove();
      window.setTimeout(() => URL.revokeObjectURL(a.href), 1000);
    });
    $("export-copy").addEventListener("click", () => void navigator.clipboard?.writeText(this.exportText()).catch(() => undefined));
    $("export-close").addEventListener("click", () => $<HTMLDialogElement>("export-dialog").close());
  }

  // ---------------------------------------------------------------- import
  private openImport(): void {
    $("import-error").textContent = "";
    $<HTMLDialogElement>("import-dialog").showModal();
  }

  private wireImport(): void {
    const text = $<HTMLTextAreaElement>("import-text");
    const file = $<HTMLInputElement>("import-file");
    file.addEventListener("change", async () => {
      const f = file.files?.[0];
      if (f) text.value = await f.text();
    });
    $("import-apply").addEventListener("click", async () => {
      const err = $("import-error");
      err.textContent = "";
      let doc;
      try {
        doc = importStack(text.value);
      } catch (e) {
        err.textContent = (e as Error).message;
        return;
      }
      const ok = await this.editor.stack(`import ${doc.name ?? "stack"}`, () => api.putStack(doc));
      if (ok) $<HTMLDialogElement>("import-dialog").close();
      else err.textContent = "The server refused the stack (see the message above); the stack in force is unchanged.";
    });
    $("import-close").addEventListener("click", () => $<HTMLDialogElement>("import-dialog").close());
  }
}
