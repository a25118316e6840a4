"""Order the candidate guides automatically, beside the hand-made order.

In: input.frames (aligned frames file), input.selection (cleaning's selection.csv, to name a
candidate marker that it dropped), params.candidates (name -> markers, axes),
params.n_components, params.hand_made (component names of the study's guide set).
Out: output.order (CSV: step, chosen, explained, cumulative, runner_up, margin, hand_made),
output.shares (every candidate's share at every step), output.guide_set (YAML guide set).
"""

import yaml

from gnome.files import log_to, read_table, write_csv, write_text
from gnome.frames import Frames
from gnome.guides import guide_set_from_order, order_guides
from gnome.selection import require_kept

log = log_to(snakemake.log[0])
frames = Frames.load(snakemake.input.frames)
params = snakemake.params
require_kept(params.candidates, read_table(snakemake.input.selection), context="config guide_candidates")
order, shares = order_guides(
    frames.coords, frames.markers.tolist(), params.candidates, n_components=params.n_components
)
hand_made = list(params.hand_made) + [""] * len(order)
order["hand_made"] = hand_made[: len(order)]
write_csv(order, snakemake.output.order)
write_csv(shares, snakemake.output.shares)
guide_set = guide_set_from_order(order, params.candidates)
write_text(yaml.safe_dump({"ordered": guide_set}, sort_keys=False), snakemake.output.guide_set)
log.info("order found: %s", ", ".join(order["chosen"]))
