"""The mission in the browser: a live observer of ``coopnav run`` (``view.live.LiveView``)
and a replay of a run directory (``view.live.replay_view``), served on loopback by the
standard library (``view.server``), drawn by a page without a build step (``static/``)."""
