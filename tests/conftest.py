import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="session")
def static_sequence(tmp_path_factory):
    """A small synthetic static sequence (0.3 s, low sensitivity) written with the real writer."""
    from evlc_sim import resolve_config, write_sequence

    out = tmp_path_factory.mktemp("seq") / "static_low"
    cfg = resolve_config("static", "low", 1200.0, 0.3, 0)
    write_sequence(cfg, out)
    return out


@pytest.fixture(scope="session")
def wall_sequence(tmp_path_factory):
    """A short analytic-wall sequence (0.15 s, 5 m, medium sensitivity) with the full ground truth."""
    from evlc_sim import resolve_config, write_sequence

    out = tmp_path_factory.mktemp("wall") / "wall_5m"
    cfg = resolve_config("static", "medium", 1200.0, 0.15, 3, overrides=["scene.backend=analytic",
                                                                      "static.distance_m=5"])
    write_sequence(cfg, out)
    return out
