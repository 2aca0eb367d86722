"""Reproducing the E-VLC paper: its published numbers (:mod:`.paper`), per-sequence statistics streamed
window by window (:mod:`.stats`), the localization runs (:mod:`.runs`), the paper's tables and figures on a
suite (:mod:`.report`, ``evlc-sim evaluate``), the quick suite (:mod:`.quick`) and the comparison of two
sequences or of one with the paper (:mod:`.compare`, ``evlc-sim compare``)."""
