/** The Taskstack playground: builds the panels and connects them to the server. Every control
 *  writes through the REST API; what is shown follows the replies, the telemetry stream (its
 *  `version` makes the page re-read the stack) and GET /api/health. */
import "./style.css";
import { api, type ConflictRow } from "./api";
import { Connection } from "./connection";
import { $ } from "./dom";
import { Editor } from "./edits";
import { FailuresPanel } from "./panels/failures-panel";
import { GhostPanel } from "./panels/ghost-panel";
import { InfeasiblePanel } from "./panels/infeasible";
import { JointSliders } from "./panels/joint-sliders";
import { Messages } from "./panels/messages";
import { RecordPanel } from "./panels/record";
import { ReplayPanel } from "./panels/replay";
import { ReplayPoseSender } from "./replay-pose";
import { RobotPicker } from "./panels/robot-picker";
import { resetCamera, ScenePanel } from "./panels/scene";
import { LayoutSplit } from "./layout-split";
import { SegmentBadge } from "./panels/segment";
import { installHelp, methodTitles } from "./help";
import { installShortcuts } from "./shortcuts";
import { TopBar } from "./topbar";
import { SharePanel } from "./panels/share";
import { SimControls } from "./panels/sim-controls";
import { SolverPanel } from "./panels/solver-panel";
import { StackPanel } from "./panels/stack-panel";
import { StackToolbar } from "./panels/stack-toolbar";
import { TaskEditor } from "./panels/task-editor";
import { JointActivity } from "./plots/joint-activity";
import { LivePlots } from "./plots/live-plots";
import { LpSparsity } from "./plots/lp-sparsity";
import { Store } from "./store";
import { TelemetryBuffer } from "./telemetry";
import type { TelemetryMessage } from "./telemetry-message";

const store = new Store();
const messages = new Messages(store);
const error = (err: unknown) => messages.error(err);
const editor = new Editor(store, messages);
const buf = new TelemetryBuffer(10);

new StackPanel($("stack"), store, editor, error);
new StackToolbar(store, editor);
new SegmentBadge(store);
new TopBar(store);
const help = installHelp();
store.on(["options", "ghost"], () => methodTitles([$("method"), $("ghost-method")]));
new InfeasiblePanel(store);
new FailuresPanel(store);
new TaskEditor(store, editor);
new SolverPanel(store, editor, error);
const ghost = new GhostPanel(store, error);
new ScenePanel(store, error);
new LayoutSplit($("scene").parentElement as HTMLElement, $("split-handle"), $("scene"), $("plot-violations").parentElement as HTMLElement);

const plots = new LivePlots(
  buf,
  { violations: $("plot-violations"), joints: $("plot-sparsity"), solve: $("plot-solve-time"), qdot: $("plot-joint-velocities") },
  () => {
    const s = store.state;
    return {
      a: s.solver ? `${s.solver.method}·${s.solver.regularization}` : "",
      b: s.ghost?.on ? `${s.ghost.method}·${s.ghost.regularization}` : null,
    };
  },
);
const activity = new JointActivity($("plot-joint-activity"), buf);
const lp = new LpSparsity($("lp-sparsity"), () => store.state.ghost?.on ?? false);

new SimControls(store, error, () => buf.clear(), (frozen) => (plots.paused = frozen));
new RobotPicker(store, error, () => afterPresetSwitch());
const share = new SharePanel(error, () => afterPresetSwitch());
new RecordPanel(error);
new JointSliders(store, error);
const replayPose = new ReplayPoseSender(error);
const replay = new ReplayPanel(buf, error, (q, joints) => replayPose.set(q, joints));

/** Options, task types, presets and the ghost: read once per (re)connection. */
async function loadSession(): Promise<void> {
  const [options, taskTypes, presets] = await Promise.all([api.solverOptions(), api.taskTypes(), api.presets()]);
  store.set({ options, taskTypes, presets });
  await Promise.all([editor.refresh(), ghost.reload()]);
}

async function afterPresetSwitch(): Promise<void> {
  buf.clear();
  editor.history.clear(); // another preset's documents are nothing to go back to
  store.set({ conflict: null, selection: null });
  await Promise.all([editor.refresh(), api.presets().then((presets) => store.set({ presets })), ghost.reload()]);
}

let generation = -1;
function onTelemetry(m: TelemetryMessage): void {
  const prev = store.state.last;
  store.set({ last: m });
  if (!replay.active) buf.push(m); // a replay open: the plots show the recording
  if (m.generation !== generation) {
    const first = generation === -1;
    generation = m.generation;
    if (!first) void afterPresetSwitch().catch(() => undefined); // switched by another page
  }
  const view = store.state.view;
  if (editor.inFlight === 0 && view && m.version !== view.version) void editor.refresh().catch(() => undefined);
  if (m.ok === false && m.status === "infeasible_hard" && prev?.ok !== false) {
    const event = [...m.events].reverse().find((e) => e.includes("solve_failed")) ?? m.status;
    const rows = (m as { conflict?: ConflictRow[] }).conflict ?? []; // when the stream names them
    store.set({ conflict: { source: "step", message: `t = ${m.t.toFixed(2)} s: ${event}`, rows } });
  }
}

const connection = new Connection({
  telemetry: onTelemetry,
  health: (h, wasDown) => {
    store.set({ serverUp: true, viserUrl: h.viser_url ?? null });
    if (wasDown || !store.state.view || !store.state.taskTypes)
      void loadSession().then(() => share.openFromLocation()).catch(() => undefined); // a shared link opens once
  },
  down: () => store.set({ serverUp: false }),
  socket: (open) => store.set({ wsOpen: open }),
});

installShortcuts(document, (action) => {
  const click = (id: string) => document.querySelector<HTMLButtonElement>(`[data-testid="${id}"]`)?.click();
  if (action === "undo") void editor.undo();
  else if (action === "redo") void editor.redo();
  else if (action === "pause") click("sim-pause");
  else if (action === "step") click("sim-step");
  else if (action === "reset") click("sim-reset");
  else if (action === "camera") void resetCamera().catch(error);
  else if (action === "help") help.toggle();
});
connection.start();
lp.start();
// 10 Hz: smooth enough for 10 s windows, and light on a machine without a GPU
window.setInterval(() => {
  plots.draw();
  if (!plots.paused) activity.draw();
}, 100);
