"""The decoder interface of the stress bench: any LED decoder behind one small protocol.

A decoder is an object with two methods (:class:`Decoder`):

* ``reset(sensor_size, protocol)``: forget everything; ``sensor_size`` is ``(width, height)`` in pixels and
  ``protocol`` the sequence's :class:`~evlc_sim.sim.protocol.ProtocolConfig` (``base_period_us``,
  ``num_bits``);
* ``decode(events) -> Detections``: take the next chunk of :data:`~evlc_sim.events.EVENT_DTYPE` events (in
  the file's arrival order, chunk after chunk) and return what it decoded in it: per detection the time
  (us), the pixel, the LED ID and optionally a confidence; optionally also the raw symbol stream
  (:class:`Symbols`), which the scoring turns into a bit error rate.

An optional ``name`` attribute labels the decoder in tables and plots.

Decoders are given by a spec string (:func:`load_decoder`): a built-in name (:data:`BUILTIN`: the time-map
decoder of :mod:`evlc_sim.pipeline.decoder` with the paper's or Prophesee's gate), a plugin name registered
by any installed package in the entry-point group :data:`ENTRY_POINT_GROUP`, or ``module:factory`` (a
callable returning a decoder, e.g. a class). ``LABEL=SPEC`` sets the label. See ``docs/decoders.md``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..errors import EvlcError
from ..sim.protocol import ProtocolConfig
from .decoder import DecoderConfig, TimeMapDecoder

#: Entry-point group in which packages register decoders (``name = "module:factory"``).
ENTRY_POINT_GROUP = "evlc_sim.decoders"


def _col(a: Any, dtype: Any) -> np.ndarray:
    return np.ascontiguousarray(np.asarray(a), dtype=dtype).reshape(-1)


@dataclass(frozen=True)
class Symbols:
    """A decoder's raw symbol stream: one entry per interval it classified at a pixel.

    Attributes:
        t_us: (S,) int64 time of the rising edge that closed the interval (us).
        x, y: (S,) int32 pixel.
        symbol: (S,) int8 0 ('0'), 1 ('1'), 2 (start) or -1 (no symbol: the interval fit none).
    """

    t_us: np.ndarray
    x: np.ndarray
    y: np.ndarray
    symbol: np.ndarray

    def __post_init__(self) -> None:
        for name, dt in (("t_us", np.int64), ("x", np.int32), ("y", np.int32), ("symbol", np.int8)):
            object.__setattr__(self, name, _col(getattr(self, name), dt))
        if not len(self.t_us) == len(self.x) == len(self.y) == len(self.symbol):
            raise EvlcError("Symbols: t_us, x, y and symbol must have one entry each per symbol")

    def __len__(self) -> int:
        return len(self.t_us)

    @staticmethod
    def empty() -> Symbols:
        return Symbols(np.zeros(0, np.int64), np.zeros(0, np.int32), np.zeros(0, np.int32), np.zeros(0, np.int8))

    @staticmethod
    def concat(parts: list[Symbols]) -> Symbols:
        if not parts:
            return Symbols.empty()
        return Symbols(*(np.concatenate([getattr(p, k) for p in parts]) for k in ("t_us", "x", "y", "symbol")))


@dataclass(frozen=True)
class Detections:
    """What a decoder reports for one chunk of events (columns, one entry per detection).

    Attributes:
        t_us: (D,) int64 time of the detection (us), normally the event that completed the word.
        x, y: (D,) int32 pixel (sensor grid; a sub-pixel decoder rounds).
        led_id: (D,) int64 decoded ID.
        confidence: (D,) float32 in [0, 1], or None when the decoder gives none.
        symbols: the raw symbols of the chunk, or None when the decoder does not expose them.
    """

    t_us: np.ndarray
    x: np.ndarray
    y: np.ndarray
    led_id: np.ndarray
    confidence: np.ndarray | None = None
    symbols: Symbols | None = field(default=None)

    def __post_init__(self) -> None:
        for name, dt in (("t_us", np.int64), ("x", np.int32), ("y", np.int32), ("led_id", np.int64)):
            object.__setattr__(self, name, _col(getattr(self, name), dt))
        if self.confidence is not None:
            object.__setattr__(self, "confidence", _col(self.confidence, np.float32))
        n = len(self.t_us)
        if not (len(self.x) == len(self.y) == len(self.led_id) == n
                and (self.confidence is None or len(self.confidence) == n)):
            raise EvlcError("Detections: t_us, x, y, led_id (and confidence) must have one entry each per "
                            "detection")

    def __len__(self) -> int:
        return len(self.t_us)

    @staticmethod
    def empty() -> Detections:
        return Detections(np.zeros(0, np.int64), np.zeros(0, np.int32), np.zeros(0, np.int32),
                          np.zeros(0, np.int64))

    @staticmethod
    def concat(parts: list[Detections]) -> Detections:
        """One :class:`Detections` of consecutive chunks (symbols kept when every chunk has them)."""
        if not parts:
            return Detections.empty()
        conf = None
        if all(p.confidence is not None for p in parts):
            conf = np.concatenate([p.confidence for p in parts])
        sym = None
        if all(p.symbols is not None for p in parts):
            sym = Symbols.concat([p.symbols for p in parts])
        return Detections(*(np.concatenate([getattr(p, k) for p in parts]) for k in ("t_us", "x", "y", "led_id")),
                          confidence=conf, symbols=sym)


@runtime_checkable
class Decoder(Protocol):
    """The interface every decoder implements (see the module docstring)."""

    def reset(self, sensor_size: tuple[int, int], protocol: ProtocolConfig) -> None:
        """Forget all state; the next :meth:`decode` starts a new sequence."""

    def decode(self, events: np.ndarray) -> Detections:
        """Decode the next chunk of events (arrival order) and return its detections."""


class TimeMapPlugin:
    """The built-in time-map decoder (:class:`~evlc_sim.pipeline.decoder.TimeMapDecoder`) as a :class:`Decoder`.

    Args:
        gate: "paper" (time map updated when dt > p - tol) or "prophesee" (dt > p).
        tolerance: interval tolerance as a fraction of p.
        symbols: expose the classified symbols (for the bit error rate).
    """

    def __init__(self, gate: str = "paper", tolerance: float = 0.1, symbols: bool = True) -> None:
        self.gate, self.tolerance, self.symbols = gate, tolerance, symbols
        self.name = f"timemap-{gate}"
        self._dec: TimeMapDecoder | None = None

    def reset(self, sensor_size: tuple[int, int], protocol: ProtocolConfig) -> None:
        w, h = sensor_size
        try:
            cfg = DecoderConfig(protocol.base_period_us, self.tolerance, protocol.num_bits, self.gate)  # type: ignore[arg-type]
        except ValueError as exc:
            raise EvlcError(f"decoder {self.name}: {exc}") from None
        self._dec = TimeMapDecoder(w, h, cfg, record_symbols=self.symbols)

    def decode(self, events: np.ndarray) -> Detections:
        if self._dec is None:
            raise EvlcError(f"decoder {self.name}: decode() called before reset()")
        idx, ids = self._dec.decode_sparse(events)
        e = events[idx]
        sym = None
        if self.symbols:
            si, sc = self._dec.last_symbols()
            s = events[si]
            sym = Symbols(s["t"], s["x"], s["y"], sc.copy())
        return Detections(e["t"], e["x"], e["y"], ids.copy(), symbols=sym)


#: Built-in decoders by name.
BUILTIN: dict[str, Callable[[], Any]] = {
    "timemap": lambda: TimeMapPlugin("paper"),
    "timemap-paper": lambda: TimeMapPlugin("paper"),
    "timemap-prophesee": lambda: TimeMapPlugin("prophesee"),
}


def registered_decoders() -> dict[str, metadata.EntryPoint]:
    """Plugins registered in the :data:`ENTRY_POINT_GROUP` entry-point group of the installed packages."""
    return {ep.name: ep for ep in metadata.entry_points(group=ENTRY_POINT_GROUP)}


def _check(obj: Any, spec: str) -> Any:
    missing = [m for m in ("reset", "decode") if not callable(getattr(obj, m, None))]
    if missing:
        raise EvlcError(f"decoder {spec!r}: the factory returned {type(obj).__name__}, which has no "
                        f"{' or '.join(missing)} method; a decoder needs reset(sensor_size, protocol) and "
                        "decode(events) (docs/decoders.md)")
    return obj


def split_spec(spec: str) -> tuple[str, str]:
    """``"LABEL=SPEC"`` or ``"SPEC"`` into ``(label, spec)`` (the label defaults to the spec)."""
    if "=" in spec:
        label, rest = spec.split("=", 1)
        if label.strip() and rest.strip():
            return label.strip(), rest.strip()
    return spec.strip(), spec.strip()


def load_decoder(spec: str) -> Any:
    """Make the decoder named by ``spec`` (see the module docstring).

    Args:
        spec: ``[LABEL=]NAME`` (built-in or registered plugin) or ``[LABEL=]module:factory``.

    Returns:
        A fresh decoder (call ``reset`` before decoding); its ``name`` is the label.

    Raises:
        EvlcError: if the name is unknown, the module cannot be imported, the factory is missing or what
            it returns is not a decoder.
    """
    label, target = split_spec(spec)
    factory: Callable[[], Any]
    if target in BUILTIN:
        factory = BUILTIN[target]
    else:
        plugins = registered_decoders()
        if target in plugins:
            try:
                factory = plugins[target].load()
            except Exception as exc:  # noqa: BLE001 (a plugin's import error is the user's to fix)
                raise EvlcError(f"decoder plugin {target!r} ({plugins[target].value}) cannot be loaded: "
                                f"{type(exc).__name__}: {exc}") from None
        elif ":" in target:
            mod_name, _, attr = target.partition(":")
            try:
                mod = importlib.import_module(mod_name)
            except ImportError as exc:
                raise EvlcError(f"decoder {target!r}: cannot import module {mod_name!r} ({exc}); put it on "
                                "PYTHONPATH or install it") from None
            factory = mod
            for part in attr.split("."):
                if not hasattr(factory, part):
                    raise EvlcError(f"decoder {target!r}: module {mod_name!r} has no attribute {attr!r}")
                factory = getattr(factory, part)
        else:
            known = sorted(BUILTIN) + sorted(plugins)
            raise EvlcError(f"unknown decoder {target!r}; give a built-in or registered name ({', '.join(known)}) "
                            "or module:factory")
    if not callable(factory):
        raise EvlcError(f"decoder {target!r}: {factory!r} is not callable")
    try:
        made = factory()
    except Exception as exc:  # noqa: BLE001 (the factory is user code)
        raise EvlcError(f"decoder {target!r}: calling the factory failed: {type(exc).__name__}: {exc}") from None
    dec = _check(made, target)
    try:
        dec.name = label
    except AttributeError:
        pass
    return dec
