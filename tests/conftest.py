import sys
from pathlib import Path

# Shared test helpers (small maps, a unicycle simulator) import as plain modules.
sys.path.insert(0, str(Path(__file__).parent / "helpers"))
