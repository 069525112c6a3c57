"""The 3D view in the browser (``bulletrov view RUN_DIR``, ``bulletrov run --view``; docs/view.md).

A driver: :mod:`~bulletrov.view.geometry` (pure: NED -> the viewer's ENU frame, the seabed's mesh),
:mod:`~bulletrov.view.run_data` (what a run folder holds), :mod:`~bulletrov.view.scene` (the world's and
the vehicles' meshes), :mod:`~bulletrov.view.server` (the viser glue), :mod:`~bulletrov.view.live` (the
observer of a live run), :mod:`~bulletrov.view.build`, :mod:`~bulletrov.view.command`. viser is the
optional extra ``bulletrov[view]``; nothing here imports it until a view starts.
"""
