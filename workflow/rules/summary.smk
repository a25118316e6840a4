# The end of a run: a short summary of what it found, and no report from a dry run.
import sys

from snakemake.logging import logger

from gnome.summary import report_path, run_summary


def report_unless_dry_run(create_report):
    """Snakemake's report step, skipped after a dry run (-n).

    With --report-after-run, Snakemake 9 builds the report after the run, and
    after a dry run too, where the files marked for the report do not exist yet
    ("marked for report but does not exist"); a dry run writes nothing, so it
    says that the run itself will write the report instead.
    """

    def create(**settings):
        if workflow.dryrun:
            logger.info("Dry run: no report is made; the run without -n writes it.")
            return
        return create_report(**settings)

    return create


workflow.create_report = report_unless_dry_run(workflow.create_report)


onsuccess:
    # What the run found, from the files it wrote; a summary never fails a run.
    try:
        text = run_summary(
            "results", files=recording_files(), report=report_path(sys.argv)
        )
    except Exception as error:
        text = f"(no summary of this run: {type(error).__name__}: {error})\n"
    if text:
        logger.info(text.rstrip("\n"))
