"""Decoders for the stress-bench tests: the docs' minimal example and two weakened copies of the built-in."""

from __future__ import annotations

import numpy as np

from evlc_sim.pipeline.decoders import Detections, TimeMapPlugin


# --- the minimal example of docs/decoders.md (keep the two in step) -------------------------------------
class ExampleDecoder:
    """Prophesee's interval rule in plain Python: per pixel, the last ON blink, the bits and the candidate."""

    name = "example"

    def reset(self, sensor_size, protocol):
        self.p = protocol.base_period_us
        self.n_bits = protocol.num_bits
        self.tol = int(self.p * 0.1)
        self.pixels = {}  # (x, y) -> [last blink us, bits seen, candidate]

    def decode(self, events):
        t_out, x_out, y_out, id_out = [], [], [], []
        for x, y, t, p in zip(events["x"].tolist(), events["y"].tolist(), events["t"].tolist(),
                              events["p"].tolist()):
            if p == 0:
                continue
            st = self.pixels.setdefault((x, y), [-10**9, 0, 0])
            dt = t - st[0]
            if dt <= self.p:  # the same blink
                continue
            st[0] = t
            k = next((k for k in (2, 3, 4) if abs(dt - k * self.p) < self.tol), None)
            if k == 2:
                st[1] += 1
            elif k == 3:
                st[2] |= 1 << st[1]
                st[1] += 1
            elif k == 4:
                if st[1] == self.n_bits:
                    t_out.append(t), x_out.append(x), y_out.append(y), id_out.append(st[2])
                st[1] = st[2] = 0
            else:
                st[1] = st[2] = 0
        return Detections(t_out, x_out, y_out, id_out)
# --- end of the example -----------------------------------------------------------------------------------


class FlipEveryOther(TimeMapPlugin):
    """The built-in decoder with bit 0 of every second detection's ID flipped (ID errors)."""

    def __init__(self) -> None:
        super().__init__("paper", symbols=False)
        self._k = 0

    def decode(self, events):
        d = super().decode(events)
        flip = (np.arange(len(d)) + self._k) % 2 == 1
        self._k += len(d)
        return Detections(d.t_us, d.x, d.y, np.where(flip, d.led_id ^ 1, d.led_id))


class DropHalf(TimeMapPlugin):
    """The built-in decoder that reports nothing in every other 20 ms (missed words)."""

    def __init__(self) -> None:
        super().__init__("paper", symbols=False)

    def decode(self, events):
        d = super().decode(events)
        keep = (d.t_us // 20_000) % 2 == 0
        return Detections(d.t_us[keep], d.x[keep], d.y[keep], d.led_id[keep])


class Broken:
    """A decoder that raises (a failing decoder must not lose the others)."""

    def reset(self, sensor_size, protocol):
        pass

    def decode(self, events):
        raise RuntimeError("this decoder is broken on purpose")
