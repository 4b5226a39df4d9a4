import sys
from pathlib import Path

# the tests' own helper modules (e.g. the 50-digit reference) import by name
sys.path.insert(0, str(Path(__file__).parent))
