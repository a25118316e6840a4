# A rerun after a kill: the temporary files that killed jobs left beside their outputs.
from snakemake.logging import logger

from gnome.files import remove_leftovers


onstart:
    # Snakemake calls this once the run holds its lock and before any job starts (never in a
    # dry run). Only files whose process is gone are removed (gnome.files.remove_leftovers), so
    # the files of a job that another Snakemake run in this folder has under way stay.
    for leftover in remove_leftovers("results"):
        logger.info(
            f"Removed {leftover}, the temporary file of a job that was killed."
        )
