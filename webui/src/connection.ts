/** The link to the server: the telemetry WebSocket (reconnecting) and GET /api/health every
 *  2 s, which says whether the server is up and where the 3D scene is. */
import { api, apiPath, type Health } from "./api";
import type { TelemetryMessage } from "./telemetry-message";

export interface ConnectionEvents {
  telemetry(m: TelemetryMessage): void;
  /** the server answered (again): `wasDown` after it did not */
  health(h: Health, wasDown: boolean): void;
  down(): void;
  socket(open: boolean): void;
}

export class Connection {
  private up = true;
  private ws: WebSocket | null = null;
  private timer: number | undefined;

  constructor(
    private readonly on: ConnectionEvents,
    private readonly pollMs = 2000,
    private readonly reconnectMs = 1000,
  ) {}

  start(): void {
    this.connect();
    void this.poll();
    this.timer = window.setInterval(() => void this.poll(), this.pollMs);
  }

  stop(): void {
    window.clearInterval(this.timer);
    this.ws?.close();
  }

  private connect(): void {
    const proto = location.protocol === "https:" ? "wss:" : "ws:";
    const ws = new WebSocket(`${proto}//${location.host}${apiPath("/ws/telemetry")}`);
    this.ws = ws;
    ws.onopen = () => this.on.socket(true);
    ws.onmessage = (e) => {
      let m: TelemetryMessage;
      try {
        m = JSON.parse(e.data as string) as TelemetryMessage;
      } catch {
        return; // a malformed message: skip it
      }
      this.on.telemetry(m);
    };
    ws.onclose = () => {
      this.on.socket(false);
      window.setTimeout(() => this.connect(), this.reconnectMs);
    };
  }

  /** Ask now (e.g. after a refused request that looked like the server is gone). */
  async poll(): Promise<void> {
    try {
      const h = await api.health();
      const wasDown = !this.up;
      this.up = true;
      this.on.health(h, wasDown);
    } catch {
      this.up = false;
      this.on.down();
    }
  }
}
