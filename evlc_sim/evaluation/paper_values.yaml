# The E-VLC paper's published numbers (Shiba et al., CVPR 2025 workshops; /work/shared/seeds/evlc-paper.tex),
# copied from its tables with their table labels and row names. tests/test_paper.py parses the .tex and
# checks these values against it, so this file cannot drift from the paper.
source: "E-VLC paper (evlc-paper.tex), CVPR 2025 workshops"

# Table 1, \label{tab:dataset} "Dataset summary." One row per motion x sensitivity; the paper groups the
# luminance levels of a motion in one row (lux lists them). events: the table's rounded "22M" etc.
dataset:
  label: tab:dataset
  caption: Dataset summary.
  rows:
    - {motion: static, lux: [600, 1200, 30000], sensitivity: low, sequences: 27, duration_s: 128.543, events: 22000000, frames: 2976, annotations: 8928}
    - {motion: static, lux: [600, 1200, 30000], sensitivity: medium, sequences: 23, duration_s: 71.686, events: 82000000, frames: 960, annotations: 2880}
    - {motion: static, lux: [600, 1200, 30000], sensitivity: high, sequences: 23, duration_s: 107.846, events: 225000000, frames: 2148, annotations: 6444}
    - {motion: translation, lux: [600, 1200], sensitivity: low, sequences: 6, duration_s: 378.37, events: 41000000, frames: 13629, annotations: 40861}
    - {motion: translation, lux: [600, 1200], sensitivity: medium, sequences: 4, duration_s: 242.7, events: 1129000000, frames: 8005, annotations: 23997}
    - {motion: translation, lux: [600, 1200], sensitivity: high, sequences: 2, duration_s: 90.2, events: 767000000, frames: 3097, annotations: 9284}
    - {motion: rotation, lux: [600, 1200], sensitivity: low, sequences: 4, duration_s: 168.9, events: 25000000, frames: 6376, annotations: 19128}
    - {motion: rotation, lux: [600, 1200], sensitivity: medium, sequences: 4, duration_s: 208.7, events: 1135000000, frames: 6991, annotations: 20973}
    - {motion: rotation, lux: [600, 1200], sensitivity: high, sequences: 4, duration_s: 252.0, events: 2031000000, frames: 9092, annotations: 27276}
    - {motion: dynamic, lux: [10, 600, 1200], sensitivity: low, sequences: 5, duration_s: 356.1, events: 62000000, frames: 13400, annotations: 40171}
    - {motion: dynamic, lux: [10, 600, 1200], sensitivity: medium, sequences: 5, duration_s: 386.0, events: 983000000, frames: 13954, annotations: 41841}
    - {motion: dynamic, lux: [10, 600, 1200], sensitivity: high, sequences: 3, duration_s: 221.0, events: 978000000, frames: 8139, annotations: 24404}
  total: {sequences: 110, duration_s: 2612.0, events: 7500000000, frames: 88700, annotations: 266200}

# Table 4, \label{tab:arucoVsEvent} "Comparison between frame-based localization and event-based
# localization using rotation sequences" (1200 lux, per the text). The frame rows are the ArUco baseline
# on the same sequences as the event row above them.
events_vs_frames:
  label: tab:arucoVsEvent
  caption: Comparison between frame-based localization and event-based localization using rotation sequences.
  lux: 1200
  rows:
    - {sensitivity: high, source: event, detected_frames: 4185, mean_m: 0.1837827717, median_m: 0.1808599722}
    - {sensitivity: high, source: frame, detected_frames: 1038, mean_m: 0.1708550848, median_m: 0.1775895286}
    - {sensitivity: medium, source: event, detected_frames: 3236, mean_m: 0.1958224683, median_m: 0.1908684359}
    - {sensitivity: medium, source: frame, detected_frames: 755, mean_m: 0.1724696516, median_m: 0.1767339713}
    - {sensitivity: low, source: event, detected_frames: 2871, mean_m: 0.2038843989, median_m: 0.197312718}
    - {sensitivity: low, source: frame, detected_frames: 374, mean_m: 0.1706582271, median_m: 0.1730221357}

# Table 5, \label{tab:detection} "Results of LED detection and localization." DR and the L1 location error
# ("Pose [m]"); method baseline = the paper's "Baseline", cmax = "Ours". Translation(XYZ) has no high
# sensitivity values (\novalue). Note: the paper's Translation(XYZ) Ours pose at low / 1200 lux equals its
# medium / 600 lux value (0.6586212096), probably a copy slip in the paper; kept as printed.
detection:
  label: tab:detection
  caption: Results of LED detection and localization.
  rows:
    - {motion: translation-z, method: baseline, sensitivity: high, lux: 1200, dr: 0.9077066501, pose_m: 1.10492668}
    - {motion: translation-z, method: baseline, sensitivity: high, lux: 600, dr: 0.9661843876, pose_m: 1.093214854}
    - {motion: translation-z, method: baseline, sensitivity: medium, lux: 1200, dr: 0.9034400545, pose_m: 1.168473458}
    - {motion: translation-z, method: baseline, sensitivity: medium, lux: 600, dr: 0.9645856663, pose_m: 1.233726022}
    - {motion: translation-z, method: baseline, sensitivity: low, lux: 1200, dr: 0.9774293591, pose_m: 0.9342335744}
    - {motion: translation-z, method: baseline, sensitivity: low, lux: 600, dr: 0.9908060453, pose_m: 1.035975547}
    - {motion: translation-z, method: cmax, sensitivity: high, lux: 1200, dr: 0.9125233064, pose_m: 0.784852701}
    - {motion: translation-z, method: cmax, sensitivity: high, lux: 600, dr: 0.9685397039, pose_m: 0.7821393613}
    - {motion: translation-z, method: cmax, sensitivity: medium, lux: 1200, dr: 0.9148501362, pose_m: 0.7526780461}
    - {motion: translation-z, method: cmax, sensitivity: medium, lux: 600, dr: 0.9697648376, pose_m: 0.8582434511}
    - {motion: translation-z, method: cmax, sensitivity: low, lux: 1200, dr: 0.9774293591, pose_m: 0.6990411547}
    - {motion: translation-z, method: cmax, sensitivity: low, lux: 600, dr: 0.9909319899, pose_m: 0.8071990698}
    - {motion: translation-xyz, method: baseline, sensitivity: high, lux: 1200, dr: null, pose_m: null}
    - {motion: translation-xyz, method: baseline, sensitivity: high, lux: 600, dr: null, pose_m: null}
    - {motion: translation-xyz, method: baseline, sensitivity: medium, lux: 1200, dr: 0.9777424483, pose_m: 0.8342718995}
    - {motion: translation-xyz, method: baseline, sensitivity: medium, lux: 600, dr: 0.9499103541, pose_m: 0.7953522011}
    - {motion: translation-xyz, method: baseline, sensitivity: low, lux: 1200, dr: 0.9669332813, pose_m: 0.8523976825}
    - {motion: translation-xyz, method: baseline, sensitivity: low, lux: 600, dr: 0.9686477644, pose_m: 0.6731176681}
    - {motion: translation-xyz, method: cmax, sensitivity: high, lux: 1200, dr: null, pose_m: null}
    - {motion: translation-xyz, method: cmax, sensitivity: high, lux: 600, dr: null, pose_m: null}
    - {motion: translation-xyz, method: cmax, sensitivity: medium, lux: 1200, dr: 0.9806240064, pose_m: 0.7363496693}
    - {motion: translation-xyz, method: cmax, sensitivity: medium, lux: 600, dr: 0.9524876737, pose_m: 0.6586212096}
    - {motion: translation-xyz, method: cmax, sensitivity: low, lux: 1200, dr: 0.9671283652, pose_m: 0.6586212096}
    - {motion: translation-xyz, method: cmax, sensitivity: low, lux: 600, dr: 0.9701472192, pose_m: 0.5623945983}
    - {motion: rotation, method: baseline, sensitivity: high, lux: 1200, dr: 0.9241322702, pose_m: 0.2868101184}
    - {motion: rotation, method: baseline, sensitivity: high, lux: 600, dr: 0.9831349206, pose_m: 0.2395641917}
    - {motion: rotation, method: baseline, sensitivity: medium, lux: 1200, dr: 0.9728812452, pose_m: 0.2188860868}
    - {motion: rotation, method: baseline, sensitivity: medium, lux: 600, dr: 0.9775205806, pose_m: 0.2542872744}
    - {motion: rotation, method: baseline, sensitivity: low, lux: 1200, dr: 0.9883333881, pose_m: 0.2273962521}
    - {motion: rotation, method: baseline, sensitivity: low, lux: 600, dr: 0.9874683031, pose_m: 0.250309141}
    - {motion: rotation, method: cmax, sensitivity: high, lux: 1200, dr: 0.9290572233, pose_m: 0.2470065617}
    - {motion: rotation, method: cmax, sensitivity: high, lux: 600, dr: 0.9831349206, pose_m: 0.1886081945}
    - {motion: rotation, method: cmax, sensitivity: medium, lux: 1200, dr: 0.9749251766, pose_m: 0.1767903052}
    - {motion: rotation, method: cmax, sensitivity: medium, lux: 600, dr: 0.980474517, pose_m: 0.206061486}
    - {motion: rotation, method: cmax, sensitivity: low, lux: 1200, dr: 0.9887623204, pose_m: 0.1746239852}
    - {motion: rotation, method: cmax, sensitivity: low, lux: 600, dr: 0.9876320228, pose_m: 0.2108162178}

# Fig. \label{fig:analysis:eventRate} and Fig. \label{fig:analysis:effectiveDistance} are images: the text
# gives no numbers for them. What the text states is kept as claims (Sec. 5, "Event-rate analysis" and
# "Effective distance of localization"); the event rate beside ours is Table 1's events / duration.
figures:
  event_rate:
    label: fig:analysis:eventRate
    claims:
      - static sequences mainly consist of events from the LED markers
      - dynamic sequences consist of LED and camera-motion events, depending on the sensitivity
      - in all scene luminance conditions the high sensitivity results in the largest amount of events
  effective_distance:
    label: fig:analysis:effectiveDistance
    static_distance_range_m: [2.0, 14.0]
    claims:
      - the frame-based method cannot detect the marker or localize in dark scenes (e.g. 600 lux)
      - the effective distance for frames is shorter under 1200 lux than under 30k lux
      - the effective distance for events does not change significantly with the scene brightness
