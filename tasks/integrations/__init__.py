"""Strict priorities for the task and limit objects of other IK libraries.

* :mod:`taskstack.integrations.mink` — `mink <https://github.com/kevinzakka/mink>`_ (MuJoCo):
  ``pip install taskstack[mink]``.
* :mod:`taskstack.integrations.pink` — `pink <https://github.com/stephane-caron/pink>`_
  (Pinocchio): ``pip install taskstack[pink]``.

mink and pink solve one weighted least-squares QP: priorities are emulated by cost weights, so a
low-priority task can always buy some of its error back from a high-priority one. Here the same
task objects are arranged in levels (highest priority first) and solved as one strict hierarchy
by :class:`taskstack.Solver`.
Importing :mod:`taskstack` (or this package) never imports mink or pink;
each submodule imports its library when it is imported itself.
"""
