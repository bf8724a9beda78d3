"""primitives/ is pure numpy/scipy: importing it pulls in no simulator, RL library or grammar."""

import subprocess
import sys

FORBIDDEN = ("mujoco", "gymnasium", "gymnasium_robotics", "torch", "stable_baselines3", "grammar")


def test_primitives_imports_only_numpy_and_scipy() -> None:
    code = (
        "import sys, primitives, primitives.library, primitives.promp, primitives.hand, "
        "primitives.continuity, primitives.segment, primitives.basis, primitives.contextual, "
        "primitives.primitive\n"
        f"print(sorted(m for m in {FORBIDDEN!r} if m in sys.modules))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "[]", result.stdout
