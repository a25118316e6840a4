"""Figures of the gnoME study, one module per family of figures.

================================  ==========================================================
module                            figures
================================  ==========================================================
:mod:`gnome.figures.layout`       the marker layout (like Figure 1 of the paper)
:mod:`gnome.figures.extremes`     the extreme positions of each component (Figure 3)
:mod:`gnome.figures.variance`     variance explained (Figures 4, 5 and 6)
:mod:`gnome.figures.marker_error` marker error by components (Figure 7) and per marker (map)
:mod:`gnome.figures.quality`      marker availability, head alignment residual
:mod:`gnome.figures.sweep`        a sweep's models side by side
:mod:`gnome.figures.inspection`   the guide inspection sheets (one step of a guided model)
:mod:`gnome.figures.style`        model order, labels and colours; :func:`save_figure`
================================  ==========================================================

The mesh over the markers and the views the marker figures draw come from :mod:`gnome.mesh`,
which draws nothing and imports no matplotlib. This package imports none of its modules, so a
script that draws one figure loads (and its rule depends on) only that figure's module.

Every ``plot_*`` function takes plain numpy arrays or pandas DataFrames, checks them before
drawing, and returns a :class:`matplotlib.figure.Figure` without saving it;
:func:`gnome.figures.style.save_figure` writes a figure as PNG and SVG, atomically and
byte-reproducibly. Figures are created with :class:`matplotlib.figure.Figure` directly, never
through ``pyplot``, so no global figure registry grows across calls and a figure is freed as
soon as it is no longer referenced.

Coordinates are in mm in the anatomical frame of :mod:`gnome.axes` (every reader's output is
turned into it): column 0 lateral (+ towards the speaker's left), 1 anterior (+ forward), 2
vertical (+ up). The frontal view plots lateral against vertical, as seen by someone facing the
speaker (the speaker's left on the right); the profile view plots anterior against vertical, as
seen from the speaker's left (the face looks right). Axes are labelled by these directions
(:data:`gnome.mesh.AXIS_LABELS_3D`).

The marker layout, Figure 3 and the marker error map also take 2-D data, positions of shape
(n_markers, 2) in the midsagittal plane (midsagittal electromagnetic articulography such as
MOCHA-TIMIT): column 0 anterior, column 1 vertical. These are drawn in one "midsagittal" panel,
anterior to the right and up up, instead of the frontal and profile views
(:data:`gnome.mesh.AXIS_LABELS_2D`).

Figures are tested through the numbers behind them, so the artists carry labels that locate
them: model lines and bar containers are labelled with the model's display label, the mesh
collections of Figure 3 with "minimum score" / "maximum score" / "neutral".
"""
