"""``python -m taskstack.benchmarks NAME [options]``: the same as ``taskstack bench NAME``."""

import sys

from taskstack.benchmarks.cli import main

sys.exit(main(sys.argv[1:]))
