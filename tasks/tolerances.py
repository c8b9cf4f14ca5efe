"""Every numerical tolerance of Taskstack, named, in one place.

Change a value here and every solver, test and benchmark follows.
"""

# Solvers
LP_PRIMAL_FEASIBILITY = 1e-9  # HiGHS primal_feasibility_tolerance
LP_DUAL_FEASIBILITY = 1e-9  # HiGHS dual_feasibility_tolerance
LP_TIME_LIMIT = 10.0  # [s] one HiGHS solve when the caller gives no budget
LP_ITERATION_LIMIT = 100_000  # simplex iterations of one HiGHS run
# The last optimal basis is checked in numpy, densely, for LPs up to this many matrix entries
# (rows × columns): the control-loop LPs (35 × 76 for the dual arm), not DT's folded LP.
KEPT_BASIS_MAX_ENTRIES = 20_000
# A kept basis' basic reduced costs vanish by construction; their residual after the solve
# may be this much of the largest basic cost (and at least LP_DUAL_FEASIBILITY). Absolute 1e-9
# refused optimal WLP bases at basic costs ~3e10 (weights) on rounding alone (|g_B| 2e-9–3e-8,
# ~1e-18 relative; HiGHS confirmed them in 0 iterations).
KEPT_BASIS_RESIDUAL_REL = 1e-14
# Dual simplex pivots from a kept basis the check refused (tasks/hlp/kernels/_pivots.py): the
# Harris ratio test lets a reduced cost cross its sign by at most this (half the dual
# feasibility tolerance, so no pivot leaves a sign the check refuses); a smaller |pivot| never
# enters; at most this many pivots per row of the LP before HiGHS takes over
KEPT_PIVOT_HARRIS = 0.5 * LP_DUAL_FEASIBILITY
KEPT_PIVOT_MIN = 1e-9
KEPT_PIVOTS_PER_ROW = 2
# A pivoted answer's objective against a cold HiGHS solve's, relative to 1 + |f| (two optimal
# vertices of one LP, rounding apart)
KEPT_PIVOT_OBJECTIVE = 1e-7
LP_UNSCALED_MAX = 1e3  # HiGHS runs unscaled when no |coefficient| or finite |bound| is larger
QP_EPS_ABS = 1e-9  # ProxSuite eps_abs (measured: at 1e-6 it drifted to wrong priorities)
QP_EPS_REL = 0.0  # ProxSuite eps_rel
QP_MAX_ITER = 1000  # ProxSuite outer iterations; with the inner cap, a bound on one solve
QP_MAX_ITER_IN = 100  # ProxSuite inner iterations per outer one (its default 1500)
QP_MIN_ITER_IN = 5  # ... and the least a time budget lowers that cap to
QP_EPS_PRIMAL_INF = 1e-12  # ProxSuite's default 1e-4 declared optimum sets of one point infeasible
QP_STRICT_RETRY_ITER = 100  # outer iterations of that strict retry (an empty set runs to the cap)
ZERO_ROW_NORM = 1e-12  # a row with a smaller norm is all-zero: constant violation
IIS_DUAL_TOL = 1e-9  # a phase-1 row dual above this belongs to the infeasibility proof
IIS_MAX_SOLVES = 500  # LP solves of the deletion filter (past it: infeasible, maybe not minimal)
ROW_TIGHT_TOL = 1e-6  # LP pattern view: a row this close to a bound is drawn tight

# Sequential reference: a solved level is kept at exactly 1ᵀw ≤ v*; only when the next LP is
# infeasible by tolerance is the keep widened to v* + w·(abs·Σ‖a‖ + rel·|v*|), w = 1, 10, 100,
# 1000 (abs in normalised units: Σ‖a‖, the level's row norms, converts it)
SLP_KEEP_ABS = 1e-9
SLP_KEEP_REL = 1e-9
SLP_MAX_WIDEN = 1e3

# Adaptive WLP
# A test solve better than ABS·Σ‖a‖ + REL·|v| is a hierarchy failure (a level no larger than
# that is not checked). ABS is in normalised units, as the LP's tolerances: Σ‖a‖ (the level's
# row norms) converts it to the document's. It must sit at the LP's own tolerance: on nearly
# singular problems a level left 3e-7 too high lets the weighted objective buy a 4e-4 gain at
# a lower level (measured); with levels scaled 10^±6 an absolute 1e-9 let a lower level gain
# 0.24 (tests/hlp/test_robustness.py).
ADAPT_IMPROVEMENT = 1e-9
ADAPT_IMPROVEMENT_REL = 1e-9
# A basis proves a level's check (tasks/hlp/methods/basis_proof.py) when every reduced cost has
# its sign to within this, relative to the largest cost of the objective: 10× stricter than the
# LP's own dual feasibility (LP_DUAL_FEASIBILITY), so a proof is never looser than a check LP.
ADAPT_BASIS_DUAL_TOL = 1e-10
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
# Every applied command (solved, or a failed step's hard-level fallback) meets the hard level
# to this: rows in their units, bounds in x units (rad/s, 1/s). The solved steps' figure.
HARD_LEVEL_APPLIED = 1e-7

# HQP baseline: a solved level's least-squares residual is fixed to within HQP_FIX_TOL;
# Tikhonov damping δ of the last level (the letter's ℓ2 weight was 1e-6)
HQP_DAMPING = 1e-6
HQP_FIX_TOL = 1e-7  # ProxSuite residuals are ~1e-9: tighter fixes over-determine the set

# Certificates (taskstack.hlp.certificate), all checked by `verify` from the numbers alone.
# Hard row r: violation / ‖a_r‖ ≤ PRIMAL · max(1, |bound_r| / ‖a_r‖) (a distance in x units);
# box and rate box: violation ≤ PRIMAL · max(1, |bound|).
CERT_PRIMAL = 1e-7
# Stationarity of level k's dual, per variable i: |Σ a_ri y_r + z_i − c_i| ≤ STATIONARITY ·
# (1 + Σ |a_ri y_r| + |z_i| + |c_i|), i.e. relative to the terms that were summed.
CERT_STATIONARITY = 1e-9
# Duality gap of level k: v_k(x) − D_k ≤ GAP_ABS + GAP_REL · S_k + GAP_DISTANCE · W_k, S_k the
# sum of the magnitudes of every term of v_k(x) and D_k (rounding), W_k = N_k + Σ|y_0r|‖a_0r‖ +
# Σ|z_i| + Σ_{i<k} π_i N_i (N_i = Σ_j ‖a_ij‖): what a margin of GAP_DISTANCE (a distance, x
# units) on the hard rows, box and keeps would add to the bound. A level's units drop out.
# Measured (slp, wlp-adaptive, dt; 100 random hierarchies + 60 random-family problems, none and
# l1): the largest gap was 0.8 % of its tolerance; without the box noise cleanup in certify,
# ±1e6 boxes made gaps of 5e-6.
CERT_GAP_ABS = 1e-12
CERT_GAP_REL = 1e-9
CERT_GAP_DISTANCE = 1e-9  # = LP_PRIMAL_FEASIBILITY: the margin HiGHS itself works to
# Sign conditions (multiplier on an infinite side, |y| above its cap, π < 0) are exact: certify
# projects onto them, and what the projection moves shows up in the stationarity residual.
CERT_SIGN = 0.0
CERT_PSD = 1e-9  # ℓ2 step: λ_min(Q) ≥ −PSD · max(1, ‖Q‖₂), else no ℓ2 certificate
# Least-squares levels (hqp): certify solves min ∇f(x)·x' over the level's kept set for the
# multipliers; where the box is infinite x' is held within TRUST·max(1, ‖x‖∞) of x, so rounding
# noise in ∇f along a free direction cannot make that LP unbounded (a multiplier of this
# artificial box is then ~noise and falls into the stationarity residual).
CERT_QP_TRUST = 1e3
# ... and it linearises at x polished on x's active set: constraints and sides within ACTIVE
# (a distance, relative to max(1, ‖x‖∞)) of x are held; hqp's answers sit ~1e-9 from theirs.
# A wrong guess costs nothing: the polished candidate is kept only when its bound is best.
CERT_QP_ACTIVE = 1e-6

# DAQP (tasks/hlp/backends/daqp.py). Its default primal_tol 1e-6 is also the accuracy of the
# residuals a hierarchy fixes: 1e-6 errors in x against the exact cascade (measured); 1e-9
# gave ~1e-9 on the same stacks and no failures on the random family or the dual-arm sequence.
DAQP_PRIMAL_TOL = 1e-9
DAQP_ITER_LIMIT = 10_000  # active-set iterations of one solve (all levels of a hierarchy)
# Soft-constraint regularisation ρ of a DAQP hierarchy (its default 1e-6). With the tight
# primal_tol any ρ in 1e-10…1e-7 gave ~1e-10 against the exact cascade; below 1e-10 levels fail.
DAQP_RHO_SOFT = 1e-8
QP_TIME_LIMIT = 1.0  # [s] one QP solve (either backend) when the caller gives no budget
# ProxSuite has no clock: a time budget becomes an outer-iteration cap, one inner iteration
# costing this × (columns + rows)² seconds until a kept QP has measured its own rate.
QP_PROXSUITE_S_PER_ITER = 8e-9  # 2.5× the rate measured at 60 × 200: a prior that errs long
# HQP with DAQP (tasks/hlp/methods/hqp.py): rows of a level are padded to the level's largest
# norm ν on a column fixed at 0 when their norm is ≥ PAD·ν (padding a shorter row cancels
# ~(1/PAD)² of its digits); shorter rows get a residual variable instead.
HQP_PAD = 0.1
# DAQP keeps each level's residuals to its primal tolerance. 1e-11 matched an exact cascade to
# ~5e-10 (1e-9: 7e-8) with no failures on the random family or the dual-arm sequence (ρ 1e-8).
# Attempts (ρ, primal tolerance) in turn until one answer meets the hard level to HARD_RETRY;
# the looser ones answered the degenerate stacks of the feasible family the first could not.
HQP_DAQP_ATTEMPTS = ((1e-8, 1e-11), (1e-7, 1e-11), (1e-9, 1e-11), (1e-8, 1e-9), (1e-8, 1e-7),
                     (1e-6, 1e-7))  # fmt: skip
HQP_HARD_RETRY = 1e-9  # measured misses of DAQP answers: ~2e-8, erratic in ρ

# ℓ2 step (tasks/hlp/methods/l2.py): min ½xᵀQx over the lexicographic optimal set, by cuts.
# A level whose optimum is ≤ SATISFIED·N_k (N_k = Σ_j ‖a_kj‖: each row met to 1e-9 in its
# unit-normalised form) keeps its rows as hard rows.
L2_SATISFIED = 1e-9
# A cut of level k is added while v_k(x) > bound_k + CUT·N_k; the QP backends hold a cut to
# ~1e-9 of its unit-normalised form, i.e. to ~1e-9·N_k in v_k.
L2_CUT = 1e-9
L2_MAX_ROUNDS = 100  # QP solves of one ℓ2 step (each adds ≥ 1 new cut; typically 1–8)
L2_HARD = 1e-7  # an ℓ2 answer must meet the hard level to this (as CERT_PRIMAL)
# Polish of a ProxSuite answer (not exact on its active set): constraints within ACTIVE of a
# bound are taken as active; the exact point on them is kept only if it is feasible and its
# KKT multipliers fit with the right signs, both to FEASIBLE.
L2_POLISH_ACTIVE = 1e-5  # ProxSuite answers sat up to ~1e-6 off their active set (measured)
L2_POLISH_FEASIBLE = 1e-9
L2_WQP_GRADIENT = 1e-6  # weighted QP (fixed-γ WLP + ℓ2): the ℓ2 gradient at the box, after scaling

# Duality trick (tasks/hlp/methods/dt.py). Its folded LP doubles per level: refused up front
# (exact size from the level sizes) above these. Measured sizes (rows, non-zeros): dual-arm
# stack 626, 2.7k; random family n=20 at 8 levels 1.8k, 27k (~0.1 s cold), 9 levels 3.5k, 53k
# (0.3–0.9 s), 10 levels 7k, 107k (0.9–2.9 s: refused); 11 one-row levels + ℓ1 27k, 98k.
DT_MAX_NNZ = 100_000
DT_MAX_ROWS = 50_000
# x bounds with |bound| ≥ DT_BOX_RELAX [x units] are left out of the folded LP (the answer is
# checked against them, and solved with them if it misses one): as coefficients of the
# weak-duality rows the random family's ±1e6 box made HiGHS fail (measured).
DT_BOX_RELAX = 1e3

# Lexicographic least-squares reference (tasks/hlp/lexls_reference.py) and hqp's level check.
# Rank of an equality block: singular values above RANK × the largest (scale-aware, never an
# absolute threshold on entries: a Jacobian entry of −8e-19 is a column, not a zero).
HQP_REF_RANK = 1e-10
HQP_REF_ACTIVE = 1e-8  # unit row within this (× (1 + ‖x‖∞)) of a bound: active when polishing
HQP_REF_MET = 1e-9  # unit row within this (× (1 + ‖x‖∞)) of its interval: residual 0, kept as a row
HQP_REF_MAX_ITER = 2000  # active-set iterations of one reference level
# hqp against the reference, per level: |‖v_k‖ − ‖v_k*‖| ≤ REL·max(both) + ABS·ν_k·(1 + ‖x‖∞),
# ν_k the level's largest row norm (ABS is a distance in x units: DAQP's hard rows hold to ~1e-9)
HQP_MATCH_REL = 1e-6
HQP_MATCH_ABS = 1e-8
# hqp's cheap level check: the part of a level's gradient outside the active constraints'
# span, relative to the gradient (DAQP's answers hold their active sets to ~1e-11; 1e-7 let a
# ProxSuite answer 1.7e-6 (relative) above a level's optimum pass on a mink stack)
HQP_CHECK_STATIONARITY = 1e-9
# ... plus the gradient a residual error of this distance [x units] leaves (levels met to
# rounding have no relative gradient to speak of); 1e-8 let two wrong answers pass
HQP_CHECK_FLOOR = 1e-11
# The compiled check's search for signed multipliers solves its subsets by a Cholesky factor of
# the Gram matrix; a pivot under this × the largest diagonal (dependent rows) takes the SVD
# instead. It only steers the search: a verdict is the λ found, checked on the slack above.
HQP_CHECK_PIVOT = 1e-12
# The second judge (tasks/hlp/lexls_judge.py): a candidate point dominates an answer only if it
# meets the hard level to this (unit rows; box in x units)
HQP_JUDGE_HARD = 1e-7
# ... keeps each higher level's norm to this (relative, plus a distance [x units] × its row norm)
HQP_JUDGE_KEEP_REL = 1e-9
HQP_JUDGE_KEEP_ABS = 1e-11
# The stack's compiled row kernels (tasks/stack/kernels.py) against the tasks' numpy rows, per
# entry [row units]: the same operations in the same order, bit for bit, except the dot
# products numpy hands to BLAS (the collision row), whose summation order may differ by ulps
STACK_KERNEL_ROWS = 1e-14
# The solver's compiled kernels (tasks/hlp/kernels) against the numpy path they mirror: the LP's
# numbers are the same bit for bit (the row norms come from numpy); the kept-basis check's LU
# and products, and the reported violations, sum in another order than LAPACK and BLAS, so x,
# duals and violations agree to this, relative to 1 + the largest magnitude
KERNEL_MATCH_RELATIVE = 1e-9
# The strict mink adapter's compiled rows (tasks/integrations/_mink_kernels.py) against mink's
# compute_jacobian and collision rows, per entry, relative to 1 + the largest |entry|: the
# errors, limit bounds and posture and joint-limit rows are bit for bit, the frame and collision
# Jacobians' products sum in another order than numpy's matmul
MINK_ROWS_RELATIVE = 1e-12
