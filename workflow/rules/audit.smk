# The audit notebook: the recordings and their checksums, the configuration, the software, and
# what each stage made of the data, every table traced to the file it was read from.
import os
import sysconfig


localrules:
    audit_study,
    render_audit,


# The notebook directive runs `jupyter-nbconvert` from PATH. When Snakemake runs from an
# environment that is not activated (`.venv/bin/snakemake`), that environment's scripts go first on
# PATH, as activating it would, so that the notebook runs with this environment's Python.
envvars:
    "PATH",


JUPYTER_SCRIPTS = sysconfig.get_path("scripts")
SEARCH_PATH = os.environ["PATH"].split(os.pathsep)
if os.path.isfile(os.path.join(JUPYTER_SCRIPTS, "jupyter-nbconvert")):
    if JUPYTER_SCRIPTS not in SEARCH_PATH:
        os.environ["PATH"] = os.pathsep.join([JUPYTER_SCRIPTS, *SEARCH_PATH])


rule audit_study:
    input:
        unpack(audit_inputs),
        library=library("../notebooks/audit.py.ipynb"),
    output:
        inputs="results/audit/inputs.csv",
        versions="results/audit/versions.csv",
        platform="results/audit/platform.csv",
    log:
        # Snakemake saves the executed notebook here; render_audit makes the audit of it.
        notebook="results/logs/audit_study/audit.ipynb",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=2000, copies=16),
        runtime=10,
    params:
        reference_markers=config["alignment"]["reference_markers"],
        components=config["claims"]["components"],
    notebook:
        "../notebooks/audit.py.ipynb"


rule render_audit:
    input:
        executed="results/logs/audit_study/audit.ipynb",
        library=library("../scripts/render_audit.py"),
    output:
        notebook="results/audit/audit.ipynb",
        html=report(
            "results/audit/audit.html",
            caption="../report/audit.rst",
            category="8 Audit",
        ),
    log:
        "results/logs/render_audit.log",
    threads: 1
    resources:
        mem_mb=input_memory(floor_mb=1000, copies=16),
        runtime=5,
    script:
        "../scripts/render_audit.py"
