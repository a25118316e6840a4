# A real session: two sentences of electromagnetic articulography from the Haskins
# IEEE rate comparison database (Tiede 2017), one female and one male speaker, 8 sensors
# at 100 Hz, head motion already removed by the lab (origin at the upper incisors,
# occlusal plane aligned; x anterior, y lateral, z vertical).
#
# Only what differs from the defaults of workflow/schemas/config.schema.yaml; the run says
# what it derives: the study's four models with the one guide set below, and
# n_components, claims.components and figures.extreme_components at its length, 3.
#
# Run from this folder (results are written to ./results):
#   ../../.venv/bin/snakemake --snakefile ../../Snakefile --workflow-profile ../../workflow/profiles/default \
#       --report-after-run --report results/report.html

corpus:
  # The sample files live beside the checkout, in shared/data (not in the repository).
  recordings: ["../../../shared/data/haskins-ieee-ema/*.mat"]
  format: mview

alignment:
  # EMA systems deliver head-corrected data: no reference markers to fit.
  method: none

guide_sets:
  # One component per articulator the sensors carry.
  haskins:
    - name: jaw open/close
      markers: [JAW, JAWL]
    - name: lips
      markers: [UL, LL, ML]
    - name: tongue
      markers: [TT, TB, TR]

validation:
  # Two recordings: each model is tested on one speaker after fitting the other.
  scheme: leave-one-utterance-out
  bootstrap: 50
