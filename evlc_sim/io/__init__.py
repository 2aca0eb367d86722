"""Reading and writing sequences in the E-VLC layout (see ``docs/format.md``)."""
