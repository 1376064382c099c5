"""The meshcat viewer: a robot, a replayed run or a live one, in the browser.

:mod:`~parallel_adaptive.viewer.viewer` holds :class:`~parallel_adaptive.viewer.viewer.Viewer`;
:mod:`~parallel_adaptive.viewer.scene` lists the shapes it draws (pure functions of
the robot); :mod:`~parallel_adaptive.viewer.process` starts and stops the web server
process, :mod:`~parallel_adaptive.viewer.server`, that serves the page to the browser.
"""
