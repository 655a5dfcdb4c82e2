import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))


def pytest_configure(config):
    # ci.sh runs every test, slow ones included; `-m "not slow"` skips them locally
    config.addinivalue_line("markers", "slow: takes more than ~30 s (run by ci.sh)")
