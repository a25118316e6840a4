"""Figure of marker availability per utterance, with what cleaning dropped.

In: input.availability (utterance x marker CSV), input.selection (kept or dropped, and why).
Out: output.png, output.svg.
"""

from gnome.figures.quality import plot_availability
from gnome.figures.style import save_figure
from gnome.files import log_to, read_table

log_to(snakemake.log[0])
# Utterance and marker names stay as written: "0021" is not 21.
availability = read_table(snakemake.input.availability, names=(), index="utterance")
selection = read_table(snakemake.input.selection)
kept = selection[selection["kept"]]
figure = plot_availability(
    availability,
    kept[kept["kind"] == "marker"]["name"].tolist(),
    kept[kept["kind"] == "utterance"]["name"].tolist(),
)
save_figure(figure, snakemake.output.png, snakemake.output.svg)
