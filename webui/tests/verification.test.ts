import { describe, expect, it } from "vitest";
import type { Verification } from "../src/api";
import { verificationText } from "../src/verification";

describe("verification pill", () => {
  it("shows the value a step reports, whichever method sent it", () => {
    const all: Verification[] = ["verified", "corrected", "slp_fallback"];
    expect(all.map(verificationText)).toEqual(all.map((v) => `verification: ${v}`));
  });

  it("says nothing was reported when the method's own answer stands", () => {
    expect(verificationText(null)).toBe("verification –");
    expect(verificationText(undefined)).toBe("verification –");
  });
});
