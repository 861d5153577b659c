"""Topologies: one module each, with its ``evaluate``, its state and its declaration.

``TOPOLOGIES`` holds those that run on the shared loop (``loop.py``), by ``powertrain.kind``;
the IMA parallel hybrid (``ima_parallel``) still has a loop of its own.
"""

from . import bev, conventional

TOPOLOGIES = {"conventional": conventional, "bev": bev}
