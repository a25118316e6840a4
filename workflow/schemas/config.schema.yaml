$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  Configuration of the gnoME workflow (config.yaml). Every key is optional: a key left out takes
  its `default`, or, where the key says `x-derived`, a value derived from the rest of the config
  (gnome.config.load_config fills both and says what it derived).
type: object
additionalProperties: false
properties:
  corpus:
    description: Where the recordings come from.
    type: object
    additionalProperties: false
    default: {}
    properties:
      simulate:
        description: Simulate the speaker of gnome.synth (true) or read `recordings` (false).
        type: boolean
        x-derived: false when `recordings` names files, true otherwise.
      recordings:
        description: Recording files of one session, one utterance per file unless `segments` cuts them; paths or glob patterns, relative to the working directory. The utterance is named after the file stem.
        type: array
        items: {type: string, minLength: 1}
        default: []
      format:
        description: Format of the recordings (c3d, trc, vicon-csv, pos, mview, table); null detects it from each file's extension and first bytes.
        type: [string, "null"]
        enum: [c3d, trc, vicon-csv, pos, mview, table, null]
        default: null
      axes:
        description: >-
          Which axis of the recordings, with its sign, points to the speaker's left (lateral),
          forward (anterior) and up (vertical), for example {lateral: "+y", anterior: "+x",
          vertical: "+z"}; 2-D (midsagittal) data give anterior and vertical only, as recording
          axes x and y. Everything after reading (figures, guide axes letters x lateral,
          y anterior, z vertical) uses these directions. null takes the format's convention:
          C3D, TRC, Vicon CSV and 3-D tables lateral +x, anterior +y, vertical +z; Carstens .pos
          and MVIEW lateral +y, anterior +x, vertical +z; 2-D data anterior +x, vertical +y
          (docs/axes.md).
        type: [object, "null"]
        additionalProperties: false
        properties:
          lateral:
            description: Recording axis and sign towards the speaker's left, for example "+y"; 3-D data only.
            type: string
            pattern: "^[+-][xyz]$"
          anterior:
            description: Recording axis and sign towards the front (out of the mouth), for example "+x".
            type: string
            pattern: "^[+-][xyz]$"
          vertical:
            description: Recording axis and sign upwards, for example "+z" (2-D data "+y").
            type: string
            pattern: "^[+-][xyz]$"
        required: [anterior, vertical]
        default: null
      options:
        description: Options of the reader, for example a channel mapping for Carstens .pos files ({channels {1 TT, 2 UL}}) or the column layout of a delimited table (see gnome.io.read_recording).
        type: object
        default: {}
      segments:
        description: Cut each recording into utterances, by the file's own segments ({tier word, labels [...]}), by a Praat TextGrid per recording ({textgrid "textgrids/{stem}.TextGrid", tier words}) or by a CSV of intervals ({intervals file.csv} with columns recording, utterance, start_s, end_s); null keeps one utterance per file (docs/preprocessing.md).
        type: [object, "null"]
        additionalProperties: false
        properties:
          tier: {type: string, description: "Segment tier of the file (for example word or phone), or with textgrid the interval tier of the TextGrids."}
          labels: {type: [array, "null"], items: {type: string}, description: "Only segments with these labels."}
          intervals: {type: string, description: "CSV of intervals (recording, utterance, start_s, end_s)."}
          textgrid:
            type: string
            pattern: "\\{stem\\}"
            description: >-
              Where each recording's Praat TextGrid is, a path pattern with {stem} (the recording's
              file name without extension) and optionally {dir} (its folder), relative to the working
              directory: "{dir}/{stem}.TextGrid" beside each recording, "textgrids/{stem}.TextGrid" in a
              folder. Each interval of the tier with a label becomes an utterance named after it
              (numbered where a label repeats).
        default: null
      truth:
        description: Optional CSV of true articulator trajectories (columns utterance, frame and one per articulator); with simulate it is the simulator's own.
        type: [string, "null"]
        default: null
  simulation:
    description: The simulated speaker (used when corpus.simulate is true).
    type: object
    additionalProperties: false
    default: {}
    properties:
      seed:
        description: Seed of the simulation; the same seed gives the same bytes.
        type: integer
        minimum: 0
        default: 2008
      vowels:
        description: Vowels of the recorded corpus (labels of gnome.synth.VOWELS).
        type: array
        items: {type: string}
        minItems: 1
        uniqueItems: true
        default: [a, e, i, o, u]
      consonants:
        description: Consonants of the recorded corpus (labels of gnome.synth.CONSONANTS).
        type: array
        items: {type: string}
        minItems: 1
        uniqueItems: true
        default: [p, b, t, d, k, g, f, v, s, z, sh, ch, x, h, m, n, ng, l, r, j]
      reliable_vowels:
        description: Vowels of the VCVs captured with all but the badly tracked markers reliable.
        type: array
        items: {type: string}
        uniqueItems: true
        default: [a, i, u]
      reliable_consonants:
        description: Consonants of the VCVs captured with all but the badly tracked markers reliable.
        type: array
        items: {type: string}
        uniqueItems: true
        default: [d, g, j, l, p, r, sh, v, z]
      noise_mm:
        description: Standard deviation of the Gaussian marker noise, in mm.
        type: number
        minimum: 0
        default: 0.15
      rate_hz:
        description: Frame rate of the simulated capture, in Hz.
        type: number
        exclusiveMinimum: 0
        default: 100.0
      speaker:
        description: >-
          Which simulated speaker (docs/simulated-speaker.md). "calibrated" is shaped like the
          paper's data: plain PCA's share of the then remaining variance per component is within
          5 points of the paper's Figure 6 (about 60, 60, 34, 25, 25, 25 %), reached by wider
          articulator ranges (all but jaw opening), soft-tissue motion that no articulator explains
          (which also slides the head reference markers a little) and slow marker jitter; the
          other models' measures are not tuned. "easy" is the articulatory model alone plus white
          marker noise, on which seven articulators explain nearly everything (plain PCA reaches
          99 % at six components).
        enum: [easy, calibrated]
        default: calibrated
  cleaning:
    description: Spike removal, gap filling and the choice of markers and utterances.
    type: object
    additionalProperties: false
    default: {}
    properties:
      max_gap_frames:
        description: Longest gap, in frames, filled by interpolation; longer gaps stay missing.
        type: integer
        minimum: 0
        default: 10
      min_utterance_frames:
        description: Fewest frames an utterance must have (after cutting takes into utterances) to be kept; shorter ones are dropped, with the reason in selection.csv. The default, 4, is the fewest samples a cubic spline through an utterance needs.
        type: integer
        minimum: 1
        default: 4
      fill_method:
        description: Interpolation of gaps, a not-a-knot cubic spline ("cubic") or a shape-preserving piecewise cubic ("pchip").
        enum: [cubic, pchip]
        default: cubic
      lowpass_hz:
        description: >-
          Cutoff (Hz) of a zero-phase Butterworth low-pass filter run, after gap filling, on each
          run of present samples of every marker (never across a gap left missing); a mapping gives
          a cutoff per marker, with default for the markers it does not name and null for a marker
          left unfiltered, for example {default: 20, TT: 40, REF: null}. Must be below half the
          frame rate. null (the default) filters nothing (docs/preprocessing.md).
        type: [number, object, "null"]
        exclusiveMinimum: 0
        additionalProperties: {type: [number, "null"], exclusiveMinimum: 0}
        default: null
      lowpass_order:
        description: Order of the Butterworth filter of lowpass_hz; it runs forwards and backwards, so its magnitude response is squared (-6 dB at the cutoff, a roll-off of twice the order).
        type: integer
        minimum: 1
        maximum: 10
        default: 4
      remove_spikes:
        description: Remove samples with implausible speed and acceleration (then treated as gaps).
        type: boolean
        default: true
      max_speed_mm_s:
        description: Speed (mm/s) above which a jump can be a spike; null derives it per marker from the data (median + 10 MAD, at least 100 mm/s).
        type: [number, "null"]
        exclusiveMinimum: 0
        default: null
      max_acceleration_mm_s2:
        description: Acceleration (mm/s^2) above which a break in the path can be a spike; null derives it per marker (median + 10 MAD, at least 10000 mm/s^2).
        type: [number, "null"]
        exclusiveMinimum: 0
        default: null
      selection:
        description: How the markers and utterances to keep are chosen, "auto" (exact branch and bound within a node budget, else the best found), "exact" or "greedy" (backward elimination).
        enum: [auto, exact, greedy]
        default: auto
      keep_markers:
        description: Markers kept even if that costs utterances (the head reference markers always are).
        type: array
        items: {type: string}
        default: []
      drop_markers:
        description: Markers never kept.
        type: array
        items: {type: string}
        default: []
      keep_utterances:
        description: Utterances kept even if that costs markers.
        type: array
        items: {type: string}
        default: []
      drop_utterances:
        description: Utterances never kept.
        type: array
        items: {type: string}
        default: []
  alignment:
    description: Removal of rigid head motion.
    type: object
    additionalProperties: false
    default: {}
    properties:
      method:
        description: '"kabsch" (least-squares rigid), "weighted" (rigid with per-marker weights), "umeyama" (rigid with a scale factor), "affine" (the exact homogeneous transform from 4 reference markers), or "none" (data already head-corrected, as EMA systems deliver them).'
        enum: [kabsch, weighted, umeyama, affine, none]
        default: kabsch
      reference_markers:
        description: Markers that move with the skull only (at least 3 in 3-D, 2 in 2-D, 4 for affine; with method none they serve only the residual diagnostic and may be empty).
        type: array
        items: {type: string}
        uniqueItems: true
        default: []
      weights:
        description: With method weighted, a weight per reference marker (for example a small one for a forehead marker that moves with the brows).
        type: object
        additionalProperties: {type: number, minimum: 0}
        default: {}
      reference:
        description: Reference configuration of the head markers, the Procrustes mean shape ("mean"), the first kept frame ("first") or a named frame ("frame").
        enum: [mean, first, frame]
        default: mean
      reference_utterance:
        description: With reference "frame", the utterance holding the reference frame (default the first kept utterance).
        type: [string, "null"]
        default: null
      reference_frame:
        description: With reference "frame", the 0-based frame index within reference_utterance.
        type: integer
        minimum: 0
        default: 0
      residual_threshold_mm:
        description: Frames whose head reference markers fit worse than this RMS distance (mm) are flagged (marker slip, a brow raise moving the forehead marker).
        type: number
        exclusiveMinimum: 0
        default: 0.5
      warn_ratio:
        description: Warn when the reference markers are this close to collinear (smallest / largest singular value of their centred configuration; coplanar for affine).
        type: number
        minimum: 0
        default: 0.1
  n_components:
    description: Number of components of every model.
    type: integer
    minimum: 1
    x-derived: the length of the guided models' guide set (the shortest, when they have several), 6 when no model is guided.
  models:
    description: The models to fit, by id (used in file names); each with its polynomial degree and guide set (null for a plain model).
    type: object
    x-derived: 'the study''s four models, plain-linear, guided-linear, plain-cubic and guided-cubic (degrees 1, 1, 3, 3), the guided ones with the config''s only guide set, or the one named paper when there are several; plain-linear and plain-cubic alone when there is no guide set.'
    minProperties: 1
    propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
    additionalProperties:
      type: object
      additionalProperties: false
      required: [degree, guide_set]
      properties:
        degree:
          description: Polynomial degree of the regression on each score (1 linear, 3 cubic).
          type: integer
          minimum: 1
          maximum: 5
        guide_set:
          description: Name of a guide set in guide_sets, or null for a plain (unguided) model.
          type: [string, "null"]
  guide_sets:
    description: Named guide sets; each a list of components in the order they are found.
    type: object
    default: {}
    propertyNames: {pattern: "^[A-Za-z0-9_-]+$"}
    additionalProperties:
      type: array
      minItems: 1
      items:
        type: object
        additionalProperties: false
        required: [name, markers]
        properties:
          name:
            description: Name of the component (the articulator it represents).
            type: string
            minLength: 1
          markers:
            description: Markers whose residual gives the component's direction.
            type: array
            items: {type: string}
            minItems: 1
            uniqueItems: true
          axes:
            description: Axes of those markers to use, as letters (x lateral, y anterior, z vertical), for example "yz"; all by default.
            type: string
            pattern: "^[xyz]{1,3}$"
  guide_candidates:
    description: Pool of candidate articulator marker groups for the automatic ordering of guides (results/guides/order.csv), by name; each with markers and optionally axes.
    type: object
    x-derived: the components of the guided models' guide set (that of guided-cubic when they differ), none when no model is guided.
    additionalProperties:
      type: object
      additionalProperties: false
      required: [markers]
      properties:
        markers: {type: array, items: {type: string}, minItems: 1, uniqueItems: true, description: "Markers of the group."}
        axes: {type: string, pattern: "^[xyz]{1,3}$", description: "Axes of those markers to use."}
  sweep:
    description: Parameter sweeps (the target rule sweep), each combination its own cached job; the three lists are given together, or none of them (no sweep).
    type: object
    additionalProperties: false
    default: {}
    properties:
      guide_sets:
        description: Guide sets to compare (names in guide_sets, or "plain" for the unguided model).
        type: array
        items: {type: string, pattern: "^[A-Za-z0-9_-]+$"}
        uniqueItems: true
        default: []
      degrees:
        description: Polynomial degrees to compare.
        type: array
        items: {type: integer, minimum: 1, maximum: 5}
        uniqueItems: true
        default: []
      alignments:
        description: Head alignment methods to compare.
        type: array
        items: {enum: [kabsch, weighted, umeyama, affine, none]}
        uniqueItems: true
        default: []
  validation:
    description: Held-out evaluation by whole utterances, and bootstrap confidence intervals of the claims.
    type: object
    additionalProperties: false
    default: {}
    properties:
      scheme:
        description: '"leave-one-vowel-out" (train on two vowel contexts, test on the third), "k-fold" (k folds of utterances) or "leave-one-utterance-out".'
        enum: [leave-one-vowel-out, k-fold, leave-one-utterance-out]
        default: k-fold
      k:
        description: Number of folds for k-fold.
        type: integer
        minimum: 2
        default: 5
      seed:
        description: Seed of the k-fold shuffle and of the bootstrap.
        type: integer
        minimum: 0
        default: 0
      bootstrap:
        description: Bootstrap resamples of utterances for the confidence intervals of the claims.
        type: integer
        minimum: 1
        default: 200
  claims:
    description: >-
      How the paper's claims are checked (results/evaluation/claims.csv, one row per statement
      of the paper; docs/outputs-and-heldout.md). A claim that holds "for each of the first six
      components" holds when it holds at each of them.
    type: object
    additionalProperties: false
    default: {}
    properties:
      components:
        description: >-
          Components the claims are checked with at most (at most n_components). Each claim is
          checked over the part of the paper's range (1 to 6 for most) up to this number; a
          claim that needs more components (component 6 against component 5) is reported as not
          possible.
        type: integer
        minimum: 2
        x-derived: n_components.
      variance_tolerance:
        description: >-
          Largest difference in cumulative variance explained (fraction, 0.02 = 2 percentage
          points) between guided cubic and plain PCA that counts as "about as much" (Section 5
          / Figure 4), at each number of components.
        type: number
        minimum: 0
        maximum: 1
        default: 0.02
      relative_variance_tolerance:
        description: >-
          Largest difference (fraction, 0.05 = 5 percentage points) between plain PCA's share of
          the then remaining variance and the paper's approximate value (Figure 6: nearly 60 %
          for components 1 and 2, about 34 % for 3, about 25 % for 4 to 6) that counts as
          "nearly" or "about".
        type: number
        minimum: 0
        maximum: 1
        default: 0.05
      relative_variance_threshold:
        description: >-
          Share of the then remaining variance that components 1 and 2 of each of the four
          models must each explain at least (Figure 6's "nearly 60 %" read loosely for every
          model: more than half).
        type: number
        minimum: 0
        maximum: 1
        default: 0.5
      identity_correlation:
        description: >-
          Smallest |r| between a plain PCA component's scores and an articulator for the
          component to be "mainly" that articulator (Section 3.3); 0.7 means the articulator
          accounts for about half the component's variance (r squared 0.49) or more. The
          articulator must also correlate more than any other.
        type: number
        minimum: 0
        maximum: 1
        default: 0.7
      plain_articulators:
        description: >-
          What plain PCA's components 1 and 2 are mainly, according to the paper (Section 3.3:
          jaw opening, then lip spreading/rounding): for each, the column of the truth file
          (corpus.truth, or the simulated speaker's) and, for sessions without a truth file,
          the name of the guided-linear component it is compared with instead.
        type: array
        minItems: 2
        maxItems: 2
        items:
          type: object
          additionalProperties: false
          required: [truth, guide]
          properties:
            truth:
              description: Column of the truth file (an articulator).
              type: string
              minLength: 1
            guide:
              description: Name of a component of the guided-linear model's guide set.
              type: string
              minLength: 1
        default:
          - {truth: jaw_open, guide: jaw open/close}
          - {truth: lip_round, guide: lip spread/round}
  figures:
    description: Figure settings.
    type: object
    additionalProperties: false
    default: {}
    properties:
      extreme_components:
        description: Number of components drawn at their extreme positions (the paper's Figure 3; at most n_components).
        type: integer
        minimum: 1
        x-derived: the smaller of 5 and n_components.
      extreme_labels:
        description: Name every marker of the neutral face in Figure 3 (the extreme positions), in each panel; false draws the meshes without names.
        type: boolean
        default: false
      mesh_triangles:
        description: The mesh drawn over the markers in Figure 3, the component animations and the explorer, as triangles of three marker names each, e.g. [[ULC, LMC, LLC]], or the path (relative to the project folder) of a triangle file with one triangle per line, three marker names separated by whitespace (by commas in a .csv file), `#` starting a comment line (docs/names-and-inputs.md); the file is an input of the rules that draw the mesh, so editing it redraws them. Every name must be one of the model's markers. null triangulates the neutral face (frontal view; the plane of 2-D data). Figure 3's profile panels are triangulated in the profile plane instead, over the markers of the speaker's left and the midline, since triangles of the frontal view fold over each other when seen from the side.
        type: [array, string, "null"]
        minLength: 1
        items:
          type: array
          items: {type: string, minLength: 1}
          minItems: 3
          maxItems: 3
        default: null
  audit:
    description: What the audit notebook (results/audit/audit.html) includes beyond the run's own files.
    type: object
    additionalProperties: false
    default: {}
    properties:
      design_records:
        description: Session records exported by the guide designer (results/designer/index.html, its button "Session as JSON"; JSON of format gnome-designer-session version 1), as paths relative to the project folder. Each is an input of the audit, which lists its steps (guide, markers, axes, degree, the plain and the guided component's share of the remaining variance) and says where it does not fit the run's data (docs/designer.md). A file that is missing, larger than 4 MiB or not such a record stops the run with its name and the field at fault.
        type: array
        items: {type: string, minLength: 1}
        uniqueItems: true
        default: []
