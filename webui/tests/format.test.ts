import { describe, expect, it } from "vitest";
import { angular, quantity, sig } from "../src/format";

describe("numbers formatted to what they mean", () => {
  it("3 significant digits, no float noise", () => {
    expect(sig(1.0471975511965976)).toBe("1.05");
    expect(sig(0.8726646259971648)).toBe("0.873");
    expect(sig(40)).toBe("40");
    expect(sig(1000)).toBe("1000");
    expect(sig(0.005)).toBe("0.005");
    expect(sig(0)).toBe("0");
    expect(sig(2.5e-7)).toBe("2.5e-7");
  });

  it("with their unit, and angles in degrees too", () => {
    expect(quantity(1.0471975511965976, "rad/s²")).toBe("1.05 rad/s²");
    expect(angular(1.0471975511965976, "rad/s²")).toBe("1.05 rad/s² (60.0 °/s²)");
    expect(angular(0.8726646259971648, "rad/s")).toBe("0.873 rad/s (50.0 °/s)");
  });
});
