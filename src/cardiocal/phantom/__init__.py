"""The phantom simulation (Zhu 2014, sections 4.2.3-5): the mesh driven at the apex plane by the
fitted motion, the base fixed or elastically supported, the markers sampled, compared with what
was measured."""

from cardiocal.phantom.drive import BaseSupport, apex_drive
from cardiocal.phantom.simulate import PhantomRun, cycle_times, simulate_cycle

__all__ = ["BaseSupport", "PhantomRun", "apex_drive", "cycle_times", "simulate_cycle"]
