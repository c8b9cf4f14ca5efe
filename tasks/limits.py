"""Every input limit of Taskstack, named, in one place.

What a document, an edit or a request may hold. The problem document
(:mod:`taskstack.hlp.document`), the stack document and its edits, the API and the CLI all read
these, so one refusal reads the same everywhere.
"""

# Numbers (problem documents; the rows a stack builds)
MAX_MAGNITUDE = 1e9  # |coefficient|, |bound| (document units): beyond, the LPs are not reliable
MAX_GAMMA = 1e6  # γ of a level (fixed WLP weights grow as γ^levels)

# Problem documents (POST /api/solve, taskstack solve)
MAX_VARIABLES = 2000  # n above this is refused (a dense LP of that size is the user's mistake)
MAX_ROWS = 20000  # rows over all levels of one document
MAX_BATCH = 100  # documents of one batch

# Stack documents and the live session
MAX_LEVELS = 64  # levels of a stack, the hard one included
MAX_TASKS = 256  # tasks of a stack
MAX_TS = 1.0  # [s] longest control period
MAX_STEPS_PER_CALL = 1000  # POST /api/sim/step
