# The study as published, every key given. Snakemake reads this file; the workflow checks it
# against workflow/schemas/config.schema.yaml (every key is described there, and in
# docs/config-reference.md). A session config of your own holds only what differs from the
# schema's defaults: docs/configuration.md.

corpus:
  # true: simulate the speaker of gnome.synth (results/corpus/); false: read `recordings`.
  simulate: true
  # C3D files of one session, one utterance per file (paths or glob patterns).
  recordings: []
  # Optional CSV of true articulator trajectories (columns utterance, frame, articulators...).
  truth: null

simulation:
  seed: 2008
  vowels: [a, e, i, o, u]
  consonants: [p, b, t, d, k, g, f, v, s, z, sh, ch, x, h, m, n, ng, l, r, j]
  # The 27 VCVs of the study: captured with 27 markers fully reliable.
  reliable_vowels: [a, i, u]
  reliable_consonants: [d, g, j, l, p, r, sh, v, z]
  noise_mm: 0.15
  rate_hz: 100.0
  # "calibrated": shaped like the paper's data; "easy": the articulatory model plus white
  # noise, the speaker of earlier versions (docs/simulated-speaker.md).
  speaker: calibrated

cleaning:
  # Gaps of up to this many frames are filled by interpolation ("cubic" or "pchip").
  max_gap_frames: 10
  fill_method: cubic
  # Samples of implausible speed and acceleration are removed as spikes (thresholds
  # null: derived per marker from the data).
  remove_spikes: true
  max_speed_mm_s: null
  max_acceleration_mm_s2: null
  # Markers and utterances kept: the most data with every kept marker in every kept
  # frame ("auto": exact search within a budget). Force some in or out here.
  selection: auto
  keep_markers: []
  drop_markers: []
  keep_utterances: []
  drop_utterances: []

alignment:
  # kabsch (rigid), weighted, umeyama (with scale), affine (exact from 4 markers) or none.
  method: kabsch
  # Markers that move with the skull: both temples, forehead centre, nose root.
  reference_markers: [RTMP, LTMP, FHC, NSR]
  weights: {}
  # "mean": the Procrustes mean shape of the reference markers; "first" or "frame": one frame.
  reference: mean
  reference_utterance: null
  reference_frame: 0
  # Frames whose reference markers fit worse than this are flagged.
  residual_threshold_mm: 0.5
  warn_ratio: 0.1

n_components: 6

models:
  plain-linear: {degree: 1, guide_set: null}
  guided-linear: {degree: 1, guide_set: paper}
  plain-cubic: {degree: 3, guide_set: null}
  guided-cubic: {degree: 3, guide_set: paper}

guide_sets:
  # The study's components in the order they were found, each guided by the
  # markers (and optionally the axes: x lateral, y anterior, z vertical) that
  # represent one articulator.
  paper:
    - name: jaw open/close
      markers: [CHN, RCHN, LCHN]
    - name: lip spread/round
      markers: [RMC, LMC]
    - name: jaw retract/advance
      markers: [CHN, RCHN, LCHN]
      axes: y
    - name: tongue root lift/drop
      markers: [SUB1, SUB2]
    - name: lip open/close
      markers: [ULC, LLC]
      axes: z
    - name: jaw shift left/right
      markers: [CHN, RCHN, LCHN]
      axes: x

  # Alternatives to the study's choices, for the sweep (`snakemake sweep`).
  chin-only:
    - {name: jaw open/close, markers: [CHN]}
    - {name: lip spread/round, markers: [RMC, LMC]}
    - {name: jaw retract/advance, markers: [CHN], axes: y}
    - {name: tongue root lift/drop, markers: [SUB1, SUB2]}
    - {name: lip open/close, markers: [ULC, LLC], axes: z}
    - {name: jaw shift left/right, markers: [CHN], axes: x}
  chin-and-lower-lip:
    - {name: jaw open/close, markers: [CHN, RCHN, LCHN, LLC]}
    - {name: lip spread/round, markers: [RMC, LMC]}
    - {name: jaw retract/advance, markers: [CHN, RCHN, LCHN], axes: y}
    - {name: tongue root lift/drop, markers: [SUB1, SUB2]}
    - {name: lip open/close, markers: [ULC, LLC], axes: z}
    - {name: jaw shift left/right, markers: [CHN, RCHN, LCHN], axes: x}
  lips-first:
    - {name: lip spread/round, markers: [RMC, LMC]}
    - {name: jaw open/close, markers: [CHN, RCHN, LCHN]}
    - {name: jaw retract/advance, markers: [CHN, RCHN, LCHN], axes: y}
    - {name: tongue root lift/drop, markers: [SUB1, SUB2]}
    - {name: lip open/close, markers: [ULC, LLC], axes: z}
    - {name: jaw shift left/right, markers: [CHN, RCHN, LCHN], axes: x}
  tongue-before-protrusion:
    - {name: jaw open/close, markers: [CHN, RCHN, LCHN]}
    - {name: lip spread/round, markers: [RMC, LMC]}
    - {name: tongue root lift/drop, markers: [SUB1, SUB2]}
    - {name: jaw retract/advance, markers: [CHN, RCHN, LCHN], axes: y}
    - {name: lip open/close, markers: [ULC, LLC], axes: z}
    - {name: jaw shift left/right, markers: [CHN, RCHN, LCHN], axes: x}
  upper-lip-fifth:
    - {name: jaw open/close, markers: [CHN, RCHN, LCHN]}
    - {name: lip spread/round, markers: [RMC, LMC]}
    - {name: jaw retract/advance, markers: [CHN, RCHN, LCHN], axes: y}
    - {name: tongue root lift/drop, markers: [SUB1, SUB2]}
    - {name: upper lip raise, markers: [ULC, ULR, ULL], axes: z}
    - {name: jaw shift left/right, markers: [CHN, RCHN, LCHN], axes: x}
  corners-lateral:
    - {name: jaw open/close, markers: [CHN, RCHN, LCHN]}
    - {name: lip spread/round, markers: [RMC, LMC], axes: x}
    - {name: jaw retract/advance, markers: [CHN, RCHN, LCHN], axes: y}
    - {name: tongue root lift/drop, markers: [SUB1, SUB2]}
    - {name: lip open/close, markers: [ULC, LLC], axes: z}
    - {name: jaw shift left/right, markers: [CHN, RCHN, LCHN], axes: x}
  jaw-midsagittal:
    - {name: jaw open/close, markers: [CHN, RCHN, LCHN], axes: yz}
    - {name: lip spread/round, markers: [RMC, LMC]}
    - {name: jaw retract/advance, markers: [CHN, RCHN, LCHN], axes: y}
    - {name: tongue root lift/drop, markers: [SUB1, SUB2]}
    - {name: lip open/close, markers: [ULC, LLC], axes: z}
    - {name: jaw shift left/right, markers: [CHN, RCHN, LCHN], axes: x}

# A pool of candidate articulator marker groups: the workflow orders them automatically,
# choosing at each step the group whose component explains most of the remaining
# variance, and reports the order beside the paper's (results/guides/order.csv).
guide_candidates:
  jaw open/close: {markers: [CHN, RCHN, LCHN]}
  lip spread/round: {markers: [RMC, LMC]}
  jaw retract/advance: {markers: [CHN, RCHN, LCHN], axes: y}
  tongue root lift/drop: {markers: [SUB1, SUB2]}
  lip open/close: {markers: [ULC, LLC], axes: z}
  jaw shift left/right: {markers: [CHN, RCHN, LCHN], axes: x}
  upper lip raise: {markers: [ULC, ULR, ULL], axes: z}

sweep:
  # Every combination of these is its own cached job: `snakemake sweep`. "plain" is the
  # unguided model; the other names are guide sets above.
  guide_sets: [plain, paper, chin-only, chin-and-lower-lip, lips-first, tongue-before-protrusion,
               upper-lip-fifth, corners-lateral, jaw-midsagittal]
  degrees: [1, 2, 3, 5]
  alignments: [kabsch, umeyama]

validation:
  # Held-out evaluation of every model: k folds of whole utterances, leave one vowel
  # context out (train on two vowels, test on the third: polynomial models then
  # extrapolate far beyond their training scores), or leave one utterance out.
  scheme: k-fold
  k: 5
  seed: 0
  # Bootstrap resamples of utterances for the confidence intervals of the claims.
  bootstrap: 200

claims:
  # One row per statement of the paper (results/evaluation/claims.csv); each claim is checked
  # at every number of components it speaks of, up to this many.
  components: 6
  # "About as much" variance (Figure 4): within this many (fraction, 0.02 = 2 percentage points).
  variance_tolerance: 0.02
  # Figure 6's "nearly 60 %", "about 34 %", "about 25 %" for plain PCA: within 5 points.
  relative_variance_tolerance: 0.05
  # Components 1 and 2 of every model explain at least this share of the remaining variance.
  relative_variance_threshold: 0.5
  # Section 3.3: a plain component is "mainly" an articulator when |r| >= this (and highest).
  identity_correlation: 0.7
  # The articulators of plain components 1 and 2: truth file column, and guided component name.
  plain_articulators:
    - {truth: jaw_open, guide: jaw open/close}
    - {truth: lip_round, guide: lip spread/round}

figures:
  # Components drawn at their extreme positions (the paper's Figure 3).
  extreme_components: 5
  # Name the markers in Figure 3.
  extreme_labels: false
