/** The help panel (the "?" button of the top bar, or the ? key): what a level, γ, a rate bound,
 *  the regularisation and each method are, two sentences each, the letter they come from, and
 *  the keyboard shortcuts. The method texts are also the tooltips of the method lists. */
import { h } from "./dom";
import { SHORTCUTS } from "./shortcuts";

/** The letter the methods come from (its title, authors and journal; a search by its title). */
export const LETTER = {
  title: "A Weighted Method for Fast Resolution of Strictly Hierarchical Robot Task Specifications using Exact Penalty Functions",
  authors: "A. S. Sathya, G. Pipeleers, W. Decré, J. Swevers",
  venue: "IEEE Robotics and Automation Letters, 2021",
  url:
    "https://scholar.google.com/scholar?q=" +
    encodeURIComponent('"A Weighted Method for Fast Resolution of Strictly Hierarchical Robot Task Specifications"'),
};

/** Each method in two sentences (the keys are the solver's method names). */
export const METHOD_HELP: Readonly<Record<string, string>> = {
  slp: "Sequential LP: one linear program per level, each keeping the optimal violations of the levels above fixed. It is exact and the reference the others are compared to, but it solves as many LPs as there are levels.",
  wlp: "Weighted LP, the letter's method: one LP in which each level's violation is weighted far above the next (weights from γ). One solve per step, exact when the weights are large enough — which a fixed heuristic cannot promise.",
  "wlp-adaptive": "The weighted LP, verified level by level from its own solution and re-solved with larger weights (or repaired) where a level was not optimal. Exact like the sequential LP, at close to one solve per step: the default.",
  dt: "The duality trick: the lexicographic LP folded into a single LP with the dual optimality conditions of each level. Exact in one solve, but the LP grows with the levels (large stacks are refused).",
  hqp: "Hierarchical least squares: each level's ℓ2 violation is minimised, not its ℓ1 violation (DAQP's native hierarchy). The classic baseline: smooth answers that move every joint a little, where ℓ1 leaves joints at rest.",
};

/** The ideas, two sentences each. */
export const CONCEPTS: readonly { term: string; text: string }[] = [
  {
    term: "Level",
    text: "A priority level holds tasks whose rows (lb ≤ A·q̇ ≤ ub) the solver meets as well as it can without worsening any higher level. Level 0 is hard: joint limits and other rows that must hold; each lower level is relaxed by slacks, and its ℓ1 violation is what the plots show.",
  },
  {
    term: "γ (gamma)",
    text: "The weighted LP's safety factor between a level and the ones below it: the larger γ, the more a level's violation outweighs all lower ones. Too small and a lower level can win over a higher one; too large and the LP becomes badly scaled (the adaptive method raises γ only where needed).",
  },
  {
    term: "Rate bound",
    text: "A hard limit on how fast the command may change, |q̇ − q̇_prev| ≤ bound·Ts, in rad/s² (equation 10 of the letter). It smooths the motion and keeps the joints' accelerations feasible; empty switches it off.",
  },
  {
    term: "Regularisation",
    text: "What is done with the freedom the levels leave: without it the solver returns any of the equally good answers. ℓ1 adds the rows q̇ = 0 as a last level (few joints move, still an LP); ℓ2 adds ½‖q̇‖² (a unique, smooth answer, and the LP becomes a QP).",
  },
];

/** The help panel's content (a dialog body). */
export function helpContent(): HTMLElement {
  const dl = (items: { term: string; text: string; testid: string }[]) =>
    h("dl", {}, ...items.flatMap((i) => [h("dt", {}, i.term), h("dd", { "data-testid": i.testid }, i.text)]));
  const link = h("a", { href: LETTER.url, target: "_blank", rel: "noopener", "data-testid": "help-letter" }, LETTER.title);
  return h(
    "div",
    { class: "help-body" },
    h("p", {}, "The methods and presets follow the letter ", link, ` (${LETTER.authors}, ${LETTER.venue}).`),
    h("h3", {}, "The ideas"),
    dl(CONCEPTS.map((c) => ({ ...c, testid: `help-${c.term.split(" ")[0].toLowerCase()}` }))),
    h("h3", {}, "The methods"),
    dl(Object.entries(METHOD_HELP).map(([m, text]) => ({ term: m, text, testid: `help-method-${m}` }))),
    h("h3", {}, "Keyboard"),
    h(
      "table",
      { class: "keys", "data-testid": "help-shortcuts" },
      ...SHORTCUTS.map((s) => h("tr", {}, h("td", {}, h("kbd", {}, s.keys)), h("td", {}, s.what))),
    ),
    h("p", { class: "hint" }, "Shortcuts do nothing while a field has the keyboard (typing a value)."),
  );
}

/** Method names get their two sentences as tooltips (the options and the select itself). */
export function methodTitles(selects: HTMLSelectElement[]): void {
  for (const sel of selects) {
    for (const o of sel.options) o.title = METHOD_HELP[o.value] ?? "";
    sel.title = METHOD_HELP[sel.value] ?? "";
    if (!sel.dataset.titled) {
      sel.dataset.titled = "1";
      sel.addEventListener("change", () => (sel.title = METHOD_HELP[sel.value] ?? ""));
    }
  }
}

/** Wire the help button (#help-open) and the dialog (#help, data-testid "help"). */
export function installHelp(): { toggle: () => void } {
  const dlg = document.getElementById("help") as HTMLDialogElement;
  const body = document.getElementById("help-content")!;
  body.replaceChildren(helpContent());
  const toggle = () => (dlg.open ? dlg.close() : dlg.showModal());
  document.getElementById("help-open")!.addEventListener("click", toggle);
  document.getElementById("help-close")!.addEventListener("click", () => dlg.close());
  return { toggle };
}
