"""The central executive: plan, dispatch each step as a skill, monitor, replan.

:mod:`.loop` holds the :class:`~executive.execution.loop.Executive`; its settings, its
episode state and report, the monitor, the re-homing policy, what it looks at and the
task backend (problems and plans) each have a module of their own.
"""
