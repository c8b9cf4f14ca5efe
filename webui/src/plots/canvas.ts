/** Canvas plots drawn by hand (joint activity, LP sparsity): sized to their card. */

/** The size the canvas's parent offers, in CSS pixels (at least `minW` × `minH`). */
export function parentSize(canvas: HTMLCanvasElement, minW = 100, minH = 40): { W: number; H: number } {
  const body = canvas.parentElement!;
  return { W: Math.max(minW, Math.floor(body.clientWidth)), H: Math.max(minH, Math.floor(body.clientHeight)) };
}

/** The canvas at `W` × `H` CSS pixels, backed at the device's pixel ratio; its 2D context
 *  scaled to CSS pixels and cleared (null when the browser gives none). */
export function prepare(canvas: HTMLCanvasElement, W: number, H: number): CanvasRenderingContext2D | null {
  const dpr = window.devicePixelRatio || 1;
  if (canvas.width !== W * dpr || canvas.height !== H * dpr) {
    canvas.width = W * dpr;
    canvas.height = H * dpr;
    canvas.style.width = `${W}px`;
    canvas.style.height = `${H}px`;
  }
  const ctx = canvas.getContext("2d");
  if (!ctx) return null;
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, W, H);
  return ctx;
}
