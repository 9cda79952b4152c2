"""The issue's experiments, each through the real graph in lockstep: numbers printed, PNGs written.

    python -m juggler_bringup.experiments EXPERIMENT [options]     (or: juggler experiment ...)

    juggle      [--impacts N] [--seed S]   one long juggle from a drop at a random annulus point
    setpoints   [--impacts N]              apex errors over set points; a set-point change mid-run
    kicks       [--trials N]               0.3 m/s horizontal kicks while rising; recovered/total
    bifurcation [--values K1 ...]          kappa1 sweep: apex levels, Fig. 4 diagram, return maps
    observer    [--duration S] [--param N.P=V]  observer errors; 10 % dropped frames: tracks kept?
    wall        [--hits N] [--seed S]      wall juggling (``wall`` scenario): N wall hits in a row?
    realtime    [--duration S]             hardware-like real time (realtime_experiment)
    faults      [--trials cuts kills]      real time: link cuts, loss, node kills (fault_experiment)
    all         [--quick] [--seed S]       every one in turn; each figure beside docs/results.md's

Every run is the ``one_ball`` scenario's six processes (launcher.GraphProcesses) in their own
ROS domain, plus the recorder on the non-image topics and this process's probe node (sim time,
impacts, truth for timing kicks, the simulator's services and the mirror law's parameter
service). Ground truth is read only here and in the bag; no control node sees it. The numbers
come from the bag (bag_analysis, scored as juggler_bringup.scoring defines it); this package is
orchestration: ``probe`` (the node), ``harness`` (one run of the graph), one module per
experiment, ``command_line`` (argparse, ``all``). Seeds: ``--seed`` sets the
simulator's and the camera's seed, and every random choice here (drop point, kick directions).

"""

from .command_line import main

__all__ = ['main']
