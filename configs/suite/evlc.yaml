# The synthetic counterpart of the E-VLC dataset: one entry per motion x sensitivity x lux cell of the
# paper's dataset table (Table "Dataset summary", tab:dataset in the paper).
#
# Each cell names its per-cell config, configs/scenarios/<cell>.yaml, whose duration_s is the paper's mean
# sequence duration of that motion and sensitivity. The paper gives sequence counts per motion x
# sensitivity (110 in all, 2,612 s); they are spread here over the cell's lux levels (and, for the paper's
# "Translation", over translation-z and translation-xyz). One departure: Translation x High has 2 sequences
# in the paper and 4 here (one per cell), so every cell of the detection table has one: 112 sequences.
#
# Every sequence is named <cell>-<NN> (NN from 01) and gets its own seed from `seed` and its name, so adding
# or removing cells never changes the others.
#
#   evlc-sim suite evlc --out suite/                   # the whole suite (about 2,700 s of sequences)
#   evlc-sim suite evlc --out quick/ --scale 0.02      # every sequence 50x shorter
#   evlc-sim suite evlc --out s/ --cells 'static-*,rotation-high-1200' --list
name: evlc
seed: 0
cells:
  # Static: paper Low 27, Medium 23, High 23 sequences over 600, 1200, 30k lx.
  - {cell: static-low-600, sequences: 9}
  - {cell: static-low-1200, sequences: 9}
  - {cell: static-low-30000, sequences: 9}
  - {cell: static-medium-600, sequences: 8}
  - {cell: static-medium-1200, sequences: 8}
  - {cell: static-medium-30000, sequences: 7}
  - {cell: static-high-600, sequences: 8}
  - {cell: static-high-1200, sequences: 8}
  - {cell: static-high-30000, sequences: 7}
  # Translation: paper Low 6, Medium 4, High 2 over 600, 1200 lx (here: z and xyz; High 4, see above).
  - {cell: translation-z-low-600, sequences: 2}
  - {cell: translation-z-low-1200, sequences: 1}
  - {cell: translation-xyz-low-600, sequences: 1}
  - {cell: translation-xyz-low-1200, sequences: 2}
  - {cell: translation-z-medium-600, sequences: 1}
  - {cell: translation-z-medium-1200, sequences: 1}
  - {cell: translation-xyz-medium-600, sequences: 1}
  - {cell: translation-xyz-medium-1200, sequences: 1}
  - {cell: translation-z-high-600, sequences: 1}
  - {cell: translation-z-high-1200, sequences: 1}
  - {cell: translation-xyz-high-600, sequences: 1}
  - {cell: translation-xyz-high-1200, sequences: 1}
  # Rotation: paper Low 4, Medium 4, High 4 over 600, 1200 lx.
  - {cell: rotation-low-600, sequences: 2}
  - {cell: rotation-low-1200, sequences: 2}
  - {cell: rotation-medium-600, sequences: 2}
  - {cell: rotation-medium-1200, sequences: 2}
  - {cell: rotation-high-600, sequences: 2}
  - {cell: rotation-high-1200, sequences: 2}
  # Dynamic: paper Low 5, Medium 5, High 3 over 10, 600, 1200 lx.
  - {cell: dynamic-low-10, sequences: 2}
  - {cell: dynamic-low-600, sequences: 2}
  - {cell: dynamic-low-1200, sequences: 1}
  - {cell: dynamic-medium-10, sequences: 1}
  - {cell: dynamic-medium-600, sequences: 2}
  - {cell: dynamic-medium-1200, sequences: 2}
  - {cell: dynamic-high-10, sequences: 1}
  - {cell: dynamic-high-600, sequences: 1}
  - {cell: dynamic-high-1200, sequences: 1}
