"""``python -m benchmarks accuracy|dt|hotstart [options]``."""

import sys

from taskstack.benchmarks.cli import main

sys.exit(main(sys.argv[1:]))
