import sys
from pathlib import Path

from threadpoolctl import threadpool_limits

# the tests' own helper modules (e.g. the 50-digit reference) import by name
sys.path.insert(0, str(Path(__file__).parent))

# The matrices here are small (<= 100): BLAS threads only spin, and slow small
# LU solves by up to 60x when the cores are busy (see harness/isolation.py).
threadpool_limits(limits=1)
