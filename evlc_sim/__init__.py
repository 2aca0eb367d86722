"""evlc-sim: simulation and synthesis testbed for event-camera visible light communication.

Public API (everything else is internal):

* :data:`EVENT_DTYPE` and :class:`EvlcError`;
* :class:`Sequence` to read any sequence folder (synthetic or real E-VLC);
* :class:`SequenceConfig`, :func:`resolve_config`, :class:`SequenceGenerator` and :func:`write_sequence` to
  synthesise one;
* :class:`TimeMapDecoder`, :class:`Localizer` (the pipeline fed window by window) and
  :func:`localize_sequence` (the pipeline over a sequence, scored) for the pipeline.
"""

__version__ = "0.1.0"

from .errors import EvlcError  # noqa: E402
from .events import EVENT_DTYPE  # noqa: E402


def __getattr__(name: str):
    # Lazy re-exports keep `import evlc_sim` light (no numba compile, no OpenCV) for the CLI's --help.
    lazy = {
        "Sequence": ("evlc_sim.io.sequence", "Sequence"),
        "SequenceConfig": ("evlc_sim.synth.config", "SequenceConfig"),
        "SequenceGenerator": ("evlc_sim.synth.generator", "SequenceGenerator"),
        "resolve_config": ("evlc_sim.synth.config", "resolve_config"),
        "write_sequence": ("evlc_sim.io.writer", "write_sequence"),
        "TimeMapDecoder": ("evlc_sim.pipeline.decoder", "TimeMapDecoder"),
        "Localizer": ("evlc_sim.pipeline.localizer", "Localizer"),
        "localize_sequence": ("evlc_sim.pipeline.localize", "localize_sequence"),
    }
    if name in lazy:
        import importlib

        mod, attr = lazy[name]
        return getattr(importlib.import_module(mod), attr)
    raise AttributeError(f"module 'evlc_sim' has no attribute {name!r}")


__all__ = ["EVENT_DTYPE", "EvlcError", "Sequence", "SequenceConfig", "SequenceGenerator", "resolve_config",
           "write_sequence", "TimeMapDecoder", "Localizer", "localize_sequence"]
