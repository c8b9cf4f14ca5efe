/** The verification pill: the typed `Verification` of the last step, whichever method sent it. */
import type { Verification } from "./api";

/** What the pill says: how the step's optimality was established (the server's Verification),
 *  whichever method reported it; none reported means the method's own answer stands. */
export function verificationText(v: Verification | null | undefined): string {
  return v == null ? "verification –" : `verification: ${v}`;
}

export const VERIFICATION_TITLE =
  "how the last step's optimality was established: verified, corrected or slp_fallback " +
  "(adaptive WLP checks every step; DT reports its SLP fallback); – : the method's own answer";

