"""Every numerical tolerance of Taskstack, named, in one place.

Change a value here and every solver, test and benchmark follows.
"""

# Solvers
LP_PRIMAL_FEASIBILITY = 1e-9  # HiGHS primal_feasibility_tolerance
LP_DUAL_FEASIBILITY = 1e-9  # HiGHS dual_feasibility_tolerance
LP_TIME_LIMIT = 10.0  # [s] one HiGHS solve when the caller gives no budget
LP_ITERATION_LIMIT = 100_000  # simplex iterations of one HiGHS run
QP_EPS_ABS = 1e-9  # ProxSuite eps_abs (1e-6 drifts to wrong priorities, see toolnotes)
QP_EPS_REL = 0.0  # ProxSuite eps_rel
QP_MAX_ITER = 1000  # ProxSuite outer iterations; with the inner cap, a bound on one solve
QP_MAX_ITER_IN = 100  # ProxSuite inner iterations per outer one (its default 1500)
QP_EPS_PRIMAL_INF = 1e-12  # ProxSuite's default 1e-4 declared optimum sets of one point infeasible
ZERO_ROW_NORM = 1e-12  # a row with a smaller norm is all-zero: constant violation
IIS_DUAL_TOL = 1e-9  # a phase-1 row dual above this belongs to the infeasibility proof
IIS_MAX_SOLVES = 500  # LP solves of the deletion filter (past it: infeasible, maybe not minimal)
ACTIVE_SET_TOL = 1e-9  # adaptive WLP's active-set fingerprint: a slack/bound this close is active

# Sequential reference: a solved level is kept at exactly 1ᵀw ≤ v*; only when the next LP is
# infeasible by tolerance is the keep widened to v* + w·(abs + rel·|v*|), w = 1, 10, 100, 1000
SLP_KEEP_ABS = 1e-9
SLP_KEEP_REL = 1e-9
SLP_MAX_WIDEN = 1e3

# Adaptive WLP
ADAPT_VIOLATED_ROW = 1e-6  # a row with slack above this is "violated" (its set is cached)
# A test solve better than ABS + REL·|v| is a hierarchy failure. It must sit at the LP's own
# tolerance: on nearly singular problems a level left 3e-7 too high lets the weighted
# objective buy a 4e-4 gain at a lower level (measured), far outside LEVEL_MATCH.
ADAPT_IMPROVEMENT = 1e-9
ADAPT_IMPROVEMENT_REL = 1e-9
ADAPT_GAMMA_FACTOR = 10.0  # γ_i ← factor·γ_i on a detected failure
ADAPT_MAX_ITER = 30  # WLP re-solves per call, test solves excluded
ADAPT_MAX_WEIGHT_SPAN = 1e13  # adaptive never lets max ε / min ε exceed this
WLP_MAX_WEIGHT = 1e19  # fixed-γ WLP refuses larger weights (HiGHS: costs ≥ 1e20 are infinite)

# Correctness of a method against the sequential reference, per level:
# |v_k − v_k^SLP| ≤ ABS + REL·|v_k^SLP|. The letter's random family has nearly
# singular equalities: a 1e-9 slack kept at one level moves the next level's
# optimum by up to ~1e-5 (measured), so 1e-6 would count SLP's own noise. The
# authors used 1e-5 and 1e-4.
LEVEL_MATCH_ABS = 1e-5
LEVEL_MATCH_REL = 1e-5

# Robot metrics
JOINT_ACTUATED = 1e-3  # [rad/s] a joint moves when |q̇| is at least this

# HQP baseline: a solved level's least-squares residual is fixed to within HQP_FIX_TOL;
# Tikhonov damping δ of the last level (the letter's ℓ2 weight was 1e-6)
HQP_DAMPING = 1e-6
HQP_FIX_TOL = 1e-7  # ProxSuite residuals are ~1e-9: tighter fixes over-determine the set

# Certificates (tasks/hlp/certificate.py), all checked by `verify` from the numbers alone.
# Hard row r: violation / ‖a_r‖ ≤ PRIMAL · max(1, |bound_r| / ‖a_r‖) (a distance in x units);
# box and rate box: violation ≤ PRIMAL · max(1, |bound|).
CERT_PRIMAL = 1e-7
# Stationarity of level k's dual, per variable i: |Σ a_ri y_r + z_i − c_i| ≤ STATIONARITY ·
# (1 + Σ |a_ri y_r| + |z_i| + |c_i|), i.e. relative to the terms that were summed.
CERT_STATIONARITY = 1e-9
# Duality gap of level k: v_k(x) − D_k ≤ GAP_ABS + GAP_REL · S_k + GAP_DISTANCE · W_k, S_k the
# sum of the magnitudes of every term of v_k(x) and D_k (rounding), W_k = N_k + Σ_{i<k} π_i N_i
# (N_i = Σ_j ‖a_ij‖) how fast v_k(x) − D_k can change as x moves: the gap of a point within
# GAP_DISTANCE (x units) of an optimum. A level's own units drop out of both.
CERT_GAP_ABS = 1e-12
CERT_GAP_REL = 1e-9
CERT_GAP_DISTANCE = 1e-9
# Sign conditions (multiplier on an infinite side, |y| above its cap, π < 0) are exact: certify
# projects onto them, and what the projection moves shows up in the stationarity residual.
CERT_SIGN = 0.0
CERT_PSD = 1e-9  # ℓ2 step: λ_min(Q) ≥ −PSD · max(1, ‖Q‖₂), else no ℓ2 certificate
