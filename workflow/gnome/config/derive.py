"""The keys a short config leaves out, derived from the rest (the schema marks them ``x-derived``).

A session config of ten lines names its recordings, markers and guide sets; :func:`derive`
works out the models to fit, the number of components, the claims' and figures' component
counts and the guide candidates, and notes each derived key, which :func:`format_notes`
prints at the start of a run.
"""

from __future__ import annotations

import copy

#: The study's four models: id -> (degree, guided).
STUDY_MODELS = {
    "plain-linear": (1, False),
    "guided-linear": (1, True),
    "plain-cubic": (3, False),
    "guided-cubic": (3, True),
}
#: Components of every model when no model is guided and the config does not say.
UNGUIDED_COMPONENTS = 6
#: Components drawn at their extreme positions at most, unless the config says.
EXTREME_COMPONENTS = 5
#: Keys derived when a config leaves them out (the schema marks them ``x-derived``).
DERIVED = (
    "corpus.simulate",
    "models",
    "n_components",
    "claims.components",
    "figures.extreme_components",
    "guide_candidates",
)


def _main_guide_set(config):
    """The guide set of the guided models (guided-cubic's when they differ), or None."""
    models = config["models"]
    names = [m["guide_set"] for m in models.values() if m["guide_set"] is not None]
    names = [name for name in dict.fromkeys(names) if name in config["guide_sets"]]
    if not names:
        return None
    cubic = models.get("guided-cubic", {}).get("guide_set")
    return cubic if len(names) > 1 and cubic in names else names[0]


def derive(config, raw, notes):
    """Derive, in place, the keys of :data:`DERIVED` that ``raw`` leaves out; return problems."""
    problems = []
    corpus = config["corpus"]
    if "simulate" not in raw.get("corpus", {}):
        corpus["simulate"] = not corpus["recordings"]
        why = "corpus.recordings names the recordings" if corpus["recordings"] else "no corpus.recordings"
        notes.append(f"corpus.simulate: {str(corpus['simulate']).lower()} ({why})")
    guide_sets = config["guide_sets"]
    if "models" not in raw:
        if len(guide_sets) > 1 and "paper" not in guide_sets:
            example = next(iter(guide_sets))
            problems.append(
                f"config models: not given, and guide_sets holds {len(guide_sets)} sets ({', '.join(guide_sets)}); "
                f"name the models to fit, e.g. models: {{guided-cubic: {{degree: 3, guide_set: {example}}}}}, "
                "or name one guide set paper for the study's four models"
            )
            return problems
        chosen = None
        if guide_sets:
            chosen = next(iter(guide_sets)) if len(guide_sets) == 1 else "paper"
        config["models"] = {
            model: {"degree": degree, "guide_set": chosen if guided else None}
            for model, (degree, guided) in STUDY_MODELS.items()
            if chosen is not None or not guided
        }
        if chosen is None:
            notes.append("models: plain-linear and plain-cubic (there is no guide set for guided models)")
        else:
            why = "the config's only guide set" if len(guide_sets) == 1 else "the guide set named paper"
            notes.append(f"models: {', '.join(config['models'])}, the guided ones with guide set {chosen!r} ({why})")
    # Derived counts follow the guide sets that exist; unknown names are reported below.
    guided = {
        model: settings["guide_set"]
        for model, settings in config["models"].items()
        if settings["guide_set"] is not None and settings["guide_set"] in guide_sets
    }
    if "n_components" not in raw:
        lengths = {name: len(guide_sets[name]) for name in dict.fromkeys(guided.values())}
        if not lengths:
            config["n_components"] = UNGUIDED_COMPONENTS
            notes.append(f"n_components: {UNGUIDED_COMPONENTS} (no model is guided)")
        else:
            config["n_components"] = min(lengths.values())
            if len(lengths) == 1:
                why = f"the length of guide set {next(iter(lengths))!r}"
            else:
                why = "the shortest of the guide sets " + ", ".join(f"{n!r} ({k})" for n, k in lengths.items())
            notes.append(f"n_components: {config['n_components']} ({why})")
    n_components = config["n_components"]
    if "components" not in raw.get("claims", {}):
        config["claims"]["components"] = n_components
        notes.append(f"claims.components: {n_components} (n_components)")
        if n_components < 2:
            problems.append(
                f"config claims.components: derived from n_components ({n_components}), but the claims compare "
                "models at 2 components or more; set n_components to 2 or more"
            )
    if "extreme_components" not in raw.get("figures", {}):
        config["figures"]["extreme_components"] = min(EXTREME_COMPONENTS, n_components)
        notes.append(
            f"figures.extreme_components: {config['figures']['extreme_components']} "
            f"(the smaller of {EXTREME_COMPONENTS} and n_components)"
        )
    if "guide_candidates" not in raw:
        main = _main_guide_set(config)
        config["guide_candidates"] = {} if main is None else _candidates_of(guide_sets[main])
        if main is None:
            notes.append("guide_candidates: none (no model is guided)")
        else:
            notes.append(
                f"guide_candidates: the {len(guide_sets[main])} components of guide set {main!r} "
                "(for the automatic order of guides)"
            )
    return problems


def _candidates_of(guides):
    """Guide candidates (name -> markers, axes) from the components of a guide set."""
    names = [component["name"] for component in guides]
    repeated = len(set(names)) < len(names)
    candidates = {}
    for k, component in enumerate(guides):
        name = f"{k + 1} {component['name']}" if repeated else component["name"]
        candidates[name] = {key: copy.deepcopy(component[key]) for key in ("markers", "axes") if key in component}
    return candidates


def format_notes(notes):
    """The derived keys, for the terminal at the start of a run."""
    if not notes:
        return ""
    return "Derived from the config (keys it leaves out):\n" + "".join(f"  {note}\n" for note in notes)
